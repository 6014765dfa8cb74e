// Drives the view's page in headless Chromium (Debian's, through playwright-core) and prints
// what it saw as JSON on stdout; the Rust tests (tests/view.rs) check it against the run.
//   node page.mjs live URL OUT_DIR SECONDS
//     two screenshots SECONDS apart, the page's (seq, predicted seeker) pairs sampled between,
//     and its redraw rate
//   node page.mjs playback URL OUT_DIR
//     pause, seek, play through the page's own controls, with what the page showed after each
//   node page.mjs watch URL OUT_DIR SECONDS
//     keeps the page open SECONDS (a user watching; benches/viewer.sh), then its redraw rate
import { execSync } from "node:child_process";
import { chromium } from "playwright-core";

const [mode, url, outDir, secondsText] = process.argv.slice(2);
if (!["live", "playback", "watch"].includes(mode) || !url || !outDir) {
  console.error("usage: node page.mjs live|playback|watch URL OUT_DIR [SECONDS]");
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
  }, null, { timeout: 20000 });
  const shown = () => view.evaluate((el) => ({ ...el.dataset }));
  const result = { mode, errors };
  if (mode === "live") {
    const seconds = Number(secondsText || "2");
    result.first = await shown();
    await page.screenshot({ path: `${outDir}/view-1.png` });
    result.samples = [];
    const until = Date.now() + seconds * 1000;
    while (Date.now() < until) {
      const d = await shown();
      result.samples.push({ seq: Number(d.seq), predicted: Number(d.predictedSeeker) });
      await page.waitForTimeout(97);
    }
    result.second = await shown();
    await page.screenshot({ path: `${outDir}/view-2.png` });
  } else if (mode === "watch") {
    await page.waitForTimeout(Number(secondsText || "10") * 1000);
    result.last = await shown();
    // What rendering the page cost: the CPU time of every Chromium process so far.
    const times = execSync("ps -C chromium -o times=").toString().trim().split(/\s+/);
    result.chromium_cpu_s = times.reduce((sum, t) => sum + Number(t), 0);
  } else {
    const click = (name) => page.locator(name).click();
    const settle = () => page.waitForTimeout(700);
    await page.waitForFunction(() => document.getElementById("view").dataset.playing === "true");
    await click("#play"); // pause
    await settle();
    result.paused = [await shown()];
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
    await settle();
    result.sought = await shown();
    await page.screenshot({ path: `${outDir}/view-playback.png` });
    await click("#play"); // play
    await page.waitForTimeout(1200);
    result.playing = await shown();
  }
  console.log(JSON.stringify(result));
  await browser.close();
} catch (e) {
  await fail(`page.mjs: ${e.stack || e}`);
}
