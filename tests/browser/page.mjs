// Drives the view's page in headless Chromium (Debian's, through playwright-core) and prints
// what it saw as JSON on stdout; the Rust tests (tests/view.rs) check it against the run.
//   node page.mjs live URL OUT_DIR SAMPLES DISTINCT
//     once 5 s of game are shown, a screenshot; then the page's (seq, predicted seeker) pairs,
//     sampled until there are SAMPLES of DISTINCT frames and the robots have moved; then a
//     second screenshot, and the page's redraw rate
//   node page.mjs playback URL OUT_DIR
//     pause, seek, play through the page's own controls, with what the page showed after each
//   node page.mjs counters URL OUT_DIR
//     once the run's counters are shown, their rows as the page prints them
//   node page.mjs activities URL OUT_DIR ROBOTS
//     once every one of ROBOTS robots has an activity scored against the truth and someone
//     marks someone, what the page shows of that one frame: its dataset and its panel of
//     relations, and a screenshot
//   node page.mjs watch URL OUT_DIR SECONDS
//     keeps the page open SECONDS (a user watching; benches/viewer.sh), then its redraw rate
// Every wait is for a condition, under PATIENCE_MS: a slow machine only takes longer. Past it,
// the script prints what it saw with `"timedOut": "what it waited for"`, and the test says so.
import { execSync } from "node:child_process";
import { chromium } from "playwright-core";

const [mode, url, outDir, ...rest] = process.argv.slice(2);
const PATIENCE_MS = 60000;
if (!["live", "playback", "counters", "activities", "watch"].includes(mode) || !url || !outDir) {
  console.error("usage: node page.mjs live|playback|counters|activities|watch URL OUT_DIR [N]");
  process.exit(2);
}
const executablePath = process.env.CHROMIUM || "/usr/bin/chromium";
const browser = await chromium.launch({
  executablePath,
  args: ["--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-quic",
         "--no-first-run", "--disable-component-update", "--disable-sync"],
});
const fail = async (why) => {
  console.error(why);
  await browser.close();
  process.exit(1);
};
try {
  const page = await browser.newPage({ viewport: { width: 1400, height: 900 } });
  const errors = [];
  page.on("pageerror", (e) => errors.push(String(e)));
  await page.goto(url);
  const view = page.locator("#view");
  await page.waitForFunction(() => {
    const d = document.getElementById("view").dataset;
    return d.seq !== undefined && d.robots !== undefined;
  }, null, { timeout: PATIENCE_MS });
  const shown = () => view.evaluate((el) => ({ ...el.dataset }));
  const result = { mode, errors };
  // Waits until `predicate` (run in the page) holds; past PATIENCE_MS, notes what it waited for.
  const awaitPage = async (what, predicate, arg) => {
    try {
      await page.waitForFunction(predicate, arg, { timeout: PATIENCE_MS, polling: 50 });
      return true;
    } catch (e) {
      result.timedOut = what;
      return false;
    }
  };
  if (mode === "live") {
    const [wantSamples, wantDistinct] = rest.map(Number);
    // The robots start close together; by 5 s of game they have spread.
    await awaitPage("frame 300", () => Number(document.getElementById("view").dataset.seq) >= 300);
    result.first = await shown();
    await page.screenshot({ path: `${outDir}/view-1.png` });
    result.samples = [];
    const distinct = new Set();
    const until = Date.now() + PATIENCE_MS;
    for (;;) {
      const d = await shown();
      result.samples.push({ seq: Number(d.seq), predicted: Number(d.predictedSeeker) });
      distinct.add(d.seq);
      const done = result.samples.length >= wantSamples && distinct.size >= wantDistinct
        && d.robots !== result.first.robots;
      if (done) break;
      if (Date.now() > until) {
        result.timedOut = `${wantSamples} samples of ${wantDistinct} frames, the robots moved`;
        break;
      }
      await page.waitForTimeout(97);
    }
    result.second = await shown();
    await page.screenshot({ path: `${outDir}/view-2.png` });
  } else if (mode === "counters") {
    await awaitPage("the run's counters", () =>
      document.getElementById("counters").innerText.includes("deadline misses"));
    result.counters = await page.locator("#counters tr").evaluateAll((rows) =>
      rows.map((r) => [...r.cells].map((c) => c.innerText)));
  } else if (mode === "activities") {
    const robots = Number(rest[0]);
    await awaitPage(`${robots} robots' activities and a mark`, (n) => {
      const d = document.getElementById("view").dataset;
      // Every robot scored against the truth, too.
      return d.activities && d.relations && JSON.parse(d.activities).length === n
        && JSON.parse(d.relations).some((r) => r.includes(" marking "))
        && d.correct && d.correct.endsWith(`/${n}`);
    }, robots);
    // The dataset and the panel of one drawn frame, read together.
    result.frame = await page.evaluate(() => ({
      ...document.getElementById("view").dataset,
      panel: [...document.querySelectorAll("#relations tr")].map((r) => r.innerText),
      counts: document.getElementById("activity-counts").innerText,
      rolesHidden: document.getElementById("roles").hidden,
    }));
    await page.screenshot({ path: `${outDir}/activities.png` });
  } else if (mode === "watch") {
    await page.waitForTimeout(Number(rest[0] || "10") * 1000);
    result.last = await shown();
    // What rendering the page cost: the CPU time of every Chromium process so far.
    const times = execSync("ps -C chromium -o times=").toString().trim().split(/\s+/);
    result.chromium_cpu_s = times.reduce((sum, t) => sum + Number(t), 0);
  } else {
    const click = (name) => page.locator(name).click();
    // The shown frame comes to rest: the same frame twice, half a second apart.
    const atRest = async (what) => {
      const until = Date.now() + PATIENCE_MS;
      for (;;) {
        const a = await shown();
        await page.waitForTimeout(500);
        const b = await shown();
        if (a.seq === b.seq) return [a, b];
        if (Date.now() > until) {
          result.timedOut = what;
          return [a, b];
        }
      }
    };
    await awaitPage("playing", () => document.getElementById("view").dataset.playing === "true");
    await click("#play"); // pause
    await awaitPage("paused", () => document.getElementById("view").dataset.playing === "false");
    result.paused = await atRest("the paused frame to rest");
    // And it stays there.
    await page.waitForTimeout(800);
    result.paused.push(await shown());
    // Seek to a third of the way, by the slider, as a user drags it.
    const max = Number(await page.locator("#seek").getAttribute("max"));
    result.seek_to_s = max / 3;
    await page.locator("#seek").evaluate((el, v) => {
      el.value = v;
      el.dispatchEvent(new Event("input"));
      el.dispatchEvent(new Event("change"));
    }, result.seek_to_s);
    // The frames of 60 Hz recordings start at 0.
    const target = result.seek_to_s * 60;
    await awaitPage("the frame sought", (t) =>
      Math.abs(Number(document.getElementById("view").dataset.seq) - t) <= 2, target);
    // A seek keeps the pause: the page comes to rest where it was sent.
    [, result.sought] = await atRest("the sought frame to rest");
    await page.screenshot({ path: `${outDir}/view-playback.png` });
    await click("#play"); // play
    await awaitPage("playing on", (from) => {
      const d = document.getElementById("view").dataset;
      return d.playing === "true" && Number(d.seq) > from;
    }, Number(result.sought.seq));
    result.playing = await shown();
  }
  console.log(JSON.stringify(result));
  await browser.close();
} catch (e) {
  await fail(`page.mjs: ${e.stack || e}`);
}
