// The page: a client of the viewer's Foxglove WebSocket (foxglove.websocket.v1) that draws
// the field, the robots, the predicted and the true seeker, the marginals, a label timeline,
// the latency histogram and the run's counters, once per animation frame. No build step:
// plain JavaScript, served by the viewer itself.
//
// What it shows is also in the DOM, on #view, for tests and scripts: data-seq and
// data-predicted-seeker (the labelled frame drawn), data-true-seeker, data-scene-seq,
// data-robots (positions in mm, JSON), data-ball (its position in mm, JSON, or empty),
// data-bars (marginal bars: one per slot weighed), data-fps, data-connected. An activity
// model's run (/activities) sets data-seq from it, data-activities ([slot, activity, target
// slot or null] per agent, JSON), data-relations (["yellow 2 marking blue 4", ...], JSON) and
// data-correct ("right/scored" where the truth is known).
"use strict";

const SUBPROTOCOL = "foxglove.websocket.v1";
const MESSAGE_DATA = 1;
const TIMELINE_FRAMES = 600;
// Robots' own colours on the timeline (the field colours roles: predicted seeker, others).
// The paper's three robots keep their colours; further slots (teams of up to 32) go round the
// hue circle.
const ROBOT_COLORS = ["#2ec4b6", "#e9c46a", "#b070e0"];
const robotColor = (i) =>
  i < ROBOT_COLORS.length ? ROBOT_COLORS[i] : `hsl(${(i * 137.5) % 360}, 60%, 58%)`;
const COLORS = {
  seeker: "#ee5420", other: "#4080d9", otherTeam: "#d9d9cc", ball: "#ffffff",
  truth: "#33d94d", arrow: "#ffd933", yellowTeam: "#e9c46a", marking: "#e64040",
  line: "#d8dde3", dim: "#8b949e", grass: "#1f3a26", wrong: "#8a2f2f",
};

const state = {
  connected: false,
  field: { length_m: 4.0, width_m: 3.5 },
  robots: [],          // { id, team, x, y, vx, vy } in metres, from /scene
  ball: null,          // { x, y } in metres, from /scene, where the ball is seen
  sceneSeq: null,
  marginals: null,     // the latest /marginals message
  activities: null,    // the latest /activities message (an activity model's run)
  stats: null,         // the latest /stats message
  statsChanged: false,
  timeline: [],        // [predicted, truth] of the newest frames
  frames: 0,           // messages drawn from, for the status line
  info: null,
};

const $ = (id) => document.getElementById(id);
const view = $("view");

// ---- the protocol -------------------------------------------------------------------------

function connect(port) {
  const ws = new WebSocket(`ws://${location.hostname}:${port}`, [SUBPROTOCOL]);
  ws.binaryType = "arraybuffer";
  const topics = new Map(); // subscription id → topic
  const decoder = new TextDecoder();
  ws.onopen = () => { state.connected = true; };
  ws.onclose = () => {
    state.connected = false;
    setTimeout(() => connect(port), 1000); // the viewer may be restarting
  };
  ws.onmessage = (event) => {
    if (typeof event.data === "string") {
      const msg = JSON.parse(event.data);
      if (msg.op === "advertise") {
        const subscriptions = msg.channels.map((c) => {
          topics.set(c.id, c.topic);
          return { id: c.id, channelId: c.id };
        });
        ws.send(JSON.stringify({ op: "subscribe", subscriptions }));
      }
      return;
    }
    const data = new DataView(event.data);
    if (data.getUint8(0) !== MESSAGE_DATA) return;
    const topic = topics.get(data.getUint32(1, true));
    const payload = JSON.parse(decoder.decode(new Uint8Array(event.data, 13)));
    receive(topic, payload);
  };
}

function meta(entity, key) {
  const kv = entity.metadata.find((m) => m.key === key);
  return kv ? kv.value : undefined;
}

function receive(topic, msg) {
  switch (topic) {
    case "/field": {
      const size = meta(msg.entities[0], "size_mm");
      if (size) {
        const [l, w] = size.split("x").map(Number);
        state.field = { length_m: l / 1000, width_m: w / 1000 };
      }
      break;
    }
    case "/scene": {
      const ball = msg.entities.find((e) => e.id === "ball");
      state.ball = ball ? { x: ball.cylinders[0].pose.position.x, y: ball.cylinders[0].pose.position.y } : null;
      state.robots = msg.entities.filter((e) => e.id.startsWith("robot/")).map((e) => {
        const p = e.cylinders[0].pose.position;
        // The marks are the view's own (a team model marks every player of its team).
        return {
          id: Number(meta(e, "robot")), team: Number(meta(e, "team") || 0), x: p.x, y: p.y,
          vx: Number(meta(e, "vx_m_s")), vy: Number(meta(e, "vy_m_s")),
          predicted: meta(e, "predicted_seeker") === "true", truth: meta(e, "true_seeker") === "true",
          p: meta(e, "p") || "",
          activity: meta(e, "activity"), target: meta(e, "target") ? Number(meta(e, "target")) : null,
          slot: Number(meta(e, "slot") ?? -1),
        };
      });
      if (msg.entities.length) state.sceneSeq = Number(meta(msg.entities[0], "seq"));
      break;
    }
    case "/marginals":
      // A seek (or a restarted source) jumps: the timeline starts again.
      if (state.marginals && (msg.seq < state.marginals.seq || msg.seq > state.marginals.seq + 120)) {
        state.timeline = [];
      }
      state.marginals = msg;
      state.frames += 1;
      state.timeline.push([msg.predicted, msg.truth]);
      if (state.timeline.length > TIMELINE_FRAMES) state.timeline.shift();
      break;
    case "/activities":
      if (!state.activities) showActivityPanels();
      state.activities = msg;
      state.frames += 1;
      break;
    case "/stats":
      state.stats = msg;
      state.statsChanged = true;
      break;
  }
}

// ---- drawing ------------------------------------------------------------------------------

function drawField() {
  const canvas = $("field");
  const g = canvas.getContext("2d");
  const { length_m, width_m } = state.field;
  const margin = 0.25;
  const scale = Math.min(canvas.width / (length_m + 2 * margin), canvas.height / (width_m + 2 * margin));
  const cx = canvas.width / 2, cy = canvas.height / 2;
  const X = (x) => cx + x * scale, Y = (y) => cy - y * scale; // y up, as on the field
  g.fillStyle = COLORS.grass;
  g.fillRect(0, 0, canvas.width, canvas.height);
  g.strokeStyle = COLORS.line;
  g.lineWidth = 2;
  g.strokeRect(X(-length_m / 2), Y(width_m / 2), length_m * scale, width_m * scale);
  g.beginPath();
  g.moveTo(X(0), Y(width_m / 2));
  g.lineTo(X(0), Y(-width_m / 2));
  g.stroke();
  g.beginPath();
  g.arc(X(0), Y(0), (Math.min(length_m, width_m) / 8) * scale, 0, 2 * Math.PI);
  g.stroke();

  // A robot's size, but never smaller than a mark one sees (a football pitch is 100 m).
  const r = Math.max(0.09 * scale, 5);
  if (state.activities) {
    drawActivities(g, X, Y, r);
    drawBall(g, X, Y, scale);
    return;
  }
  for (const robot of state.robots) {
    const x = X(robot.x), y = Y(robot.y);
    const predicted = robot.predicted;
    if (robot.truth) {
      g.strokeStyle = COLORS.truth;
      g.lineWidth = 4;
      g.beginPath();
      g.arc(x, y, r * 1.6, 0, 2 * Math.PI);
      g.stroke();
    }
    g.fillStyle = predicted ? COLORS.seeker : robot.team === 1 ? COLORS.otherTeam : COLORS.other;
    g.beginPath();
    g.arc(x, y, r, 0, 2 * Math.PI);
    g.fill();
    const speed = Math.hypot(robot.vx, robot.vy);
    if (speed > 0.01) {
      arrow(g, x, y, X(robot.x + robot.vx * 0.5), Y(robot.y + robot.vy * 0.5), COLORS.arrow, 12);
    }
    g.fillStyle = COLORS.line;
    g.font = "bold 15px system-ui, sans-serif";
    g.textAlign = "left";
    const p = robot.p ? ` ${robot.p}` : "";
    g.fillText(`${robot.id}${p}`, x + r * 1.8, y - r * 0.9);
  }
  drawBall(g, X, Y, scale);
}

function drawBall(g, X, Y, scale) {
  if (!state.ball) return;
  g.fillStyle = COLORS.ball;
  g.strokeStyle = "#000000";
  g.lineWidth = 1;
  g.beginPath();
  g.arc(X(state.ball.x), Y(state.ball.y), Math.max(0.0215 * scale, 4), 0, 2 * Math.PI);
  g.fill();
  g.stroke();
}

function arrow(g, x, y, ex, ey, color, head) {
  const a = Math.atan2(ey - y, ex - x);
  g.strokeStyle = g.fillStyle = color;
  g.lineWidth = 3;
  g.beginPath();
  g.moveTo(x, y);
  g.lineTo(ex, ey);
  g.stroke();
  g.beginPath();
  g.moveTo(ex, ey);
  g.lineTo(ex - head * Math.cos(a - 0.4), ey - head * Math.sin(a - 0.4));
  g.lineTo(ex - head * Math.cos(a + 0.4), ey - head * Math.sin(a + 0.4));
  g.fill();
}

// An activity model's frame: the teams in their colours, each robot's activity beside it, and
// an arrow from each relation to its target (a mark in red, a pass in yellow).
function drawActivities(g, X, Y, r) {
  const bySlot = new Map(state.robots.map((robot) => [robot.slot, robot]));
  for (const robot of state.robots) {
    const target = robot.target === null ? null : bySlot.get(robot.target);
    if (!target) continue;
    const x = X(robot.x), y = Y(robot.y), tx = X(target.x), ty = Y(target.y);
    const d = Math.hypot(tx - x, ty - y);
    if (d < 2 * r) continue;
    const k = (d - 1.3 * r) / d;
    arrow(g, x, y, x + (tx - x) * k, y + (ty - y) * k,
      robot.activity === "marking" ? COLORS.marking : COLORS.arrow, 10);
  }
  g.font = "bold 13px system-ui, sans-serif";
  g.textAlign = "left";
  for (const robot of state.robots) {
    const x = X(robot.x), y = Y(robot.y);
    g.fillStyle = robot.team === 1 ? COLORS.yellowTeam : COLORS.other;
    g.beginPath();
    g.arc(x, y, r, 0, 2 * Math.PI);
    g.fill();
    g.fillStyle = COLORS.line;
    g.fillText(`${robot.id} ${robot.activity || ""}`, x + r * 1.3, y - r * 0.9);
  }
}

// The side panels of an activity model's run: who is doing what, in place of one role's bars.
function showActivityPanels() {
  $("roles").hidden = true;
  $("activities").hidden = false;
  $("legend").innerHTML = `<b style="color:var(--other)">●</b> blue
    <b style="color:#e9c46a">●</b> yellow
    <b style="color:#e64040">→</b> marks
    <b style="color:var(--arrow)">→</b> passes to`;
}

function drawActivityTable() {
  const a = state.activities;
  if (!a) return;
  const relations = a.relations.map((rel) => {
    const mark = rel.in_truth === null ? "" : rel.in_truth ? " ✓" : ` ✗ (truth: ${rel.truth_instead})`;
    const p = rel.p === null ? "" : ` ${rel.p.toFixed(2)}`;
    return `<tr><td>${rel.from} <b>${rel.activity}</b> ${rel.to}</td><td>${p}${mark}</td></tr>`;
  });
  $("relations").innerHTML = relations.join("") || "<tr><td>no relation this frame</td></tr>";
  const counts = new Map();
  for (const agent of a.agents) {
    if (agent.activity) counts.set(agent.activity, (counts.get(agent.activity) || 0) + 1);
  }
  const right = a.scored ? ` · right ${a.correct} of ${a.scored}` : "";
  $("activity-counts").textContent =
    [...counts].map(([name, n]) => `${name} ${n}`).join(" · ") + right;
}

function drawBars() {
  const m = state.marginals;
  const bars = $("bars");
  // A bar per slot the model weighs: three for the paper's model, the team for the agent
  // model (made again when the count changes, as agents join).
  const slots = m ? m.p.length : 3;
  if (bars.children.length !== slots) {
    bars.innerHTML = "";
    for (let i = 0; i < slots; i++) {
      bars.insertAdjacentHTML("beforeend",
        `<div class="bar" id="bar${i}"><span class="name">${m && m.names ? m.names[i] : `robot ${i}`}</span>` +
        `<div class="track"><div class="fill"></div></div><span class="p">–</span></div>`);
    }
  }
  if (!m) return;
  for (let i = 0; i < slots; i++) {
    const bar = $(`bar${i}`);
    bar.classList.toggle("predicted", m.predicted === i);
    bar.querySelector(".name").classList.toggle("truth", m.truth === i);
    bar.querySelector(".fill").style.width = `${(100 * m.p[i]).toFixed(1)}%`;
    bar.querySelector(".p").textContent = m.p[i].toFixed(2);
  }
}

function drawTimeline() {
  const canvas = $("timeline");
  const g = canvas.getContext("2d");
  g.clearRect(0, 0, canvas.width, canvas.height);
  const w = canvas.width / TIMELINE_FRAMES;
  const h = canvas.height / 2 - 2;
  state.timeline.forEach(([predicted, truth], i) => {
    const x = i * w;
    g.fillStyle = truth !== null && truth !== predicted ? COLORS.wrong : robotColor(predicted);
    g.fillRect(x, 0, Math.ceil(w), h);
    g.fillStyle = truth === null ? COLORS.dim : robotColor(truth);
    g.fillRect(x, h + 4, Math.ceil(w), h);
  });
}

// The run's deadline (one period of its rate, from /stats), ms to a tenth: 16.7 at 60 Hz.
function deadlineMs(s) {
  return String(Number((s.deadline_us / 1000).toFixed(1)));
}

function drawHistogram() {
  const canvas = $("histogram");
  const g = canvas.getContext("2d");
  g.clearRect(0, 0, canvas.width, canvas.height);
  const s = state.stats;
  if (!s) return;
  const { edges_us, counts } = s.histogram;
  const top = Math.max(1, ...counts);
  const n = counts.length, bottom = canvas.height - 34;
  const w = canvas.width / n;
  g.font = "11px system-ui, sans-serif";
  g.textAlign = "center";
  counts.forEach((c, i) => {
    const h = (c / top) * (bottom - 10);
    g.fillStyle = edges_us[i] >= s.deadline_us ? COLORS.wrong : COLORS.other;
    g.fillRect(i * w + 2, bottom - h, w - 4, h);
    g.fillStyle = COLORS.dim;
    const ms = edges_us[i] / 1000;
    g.fillText(ms >= 10 ? ms.toFixed(0) : String(Number(ms.toFixed(2))), i * w + w / 2, bottom + 14);
  });
  g.textAlign = "left";
  g.fillText(`each bin from (ms) · red: past the ${deadlineMs(s)} ms deadline · the run so far`, 4, canvas.height - 4);
}

function drawCounters(fps) {
  const s = state.stats;
  const rows = [["frames seen", s ? s.frames : 0]];
  if (s) {
    // A recording made offline has no stage stamps: nothing was timed.
    const timed = s.end_to_end_us.max > 0;
    const us = (v) => (timed ? `${v.toFixed(0)} µs` : "– (not timed)");
    rows.push(
      ["frames missed (gaps)", s.frames_missed],
      ["dropped by the viewer", s.view_dropped],
      [`deadline misses (> ${deadlineMs(s)} ms)`, s.deadline_misses],
      ["online error", s.online_error === null ? "–" : `${(100 * s.online_error).toFixed(2)} %`],
      ["end to end p50 / p99", `${us(s.end_to_end_us.p50)} / ${us(s.end_to_end_us.p99)}`],
      ["end to end max", us(s.end_to_end_us.max)],
    );
    for (const [hop, p99] of Object.entries(s.hop_p99_us)) rows.push([`${hop} p99`, us(p99)]);
  }
  // A live league feed: what the game controller said last.
  const r = state.marginals && state.marginals.referee;
  if (r) {
    const who = r.team ? ` (${r.team})` : "";
    rows.push(["game controller", `${r.command}${who} · ${r.stage}`]);
  }
  rows.push(["page redraws per second", fps.toFixed(0)]);
  $("counters").innerHTML = rows.map(([k, v]) => `<tr><td>${k}</td><td>${v}</td></tr>`).join("");
}

// ---- the loop -----------------------------------------------------------------------------

let fps = 0, drawn = 0, since = performance.now(), lastCounters = 0;

function frame(now) {
  drawField();
  if (state.activities) {
    drawActivityTable();
  } else {
    drawBars();
    drawTimeline();
  }
  // The histogram changes four times a second: drawn when it does.
  if (state.statsChanged) {
    drawHistogram();
    state.statsChanged = false;
  }
  drawn += 1;
  if (now - since >= 1000) {
    fps = (drawn * 1000) / (now - since);
    drawn = 0;
    since = now;
    $("fps").textContent = `${fps.toFixed(0)} fps`;
  }
  if (now - lastCounters > 250) {
    drawCounters(fps);
    lastCounters = now;
  }
  const m = state.marginals || state.activities;
  const status = $("status");
  status.textContent = state.connected
    ? `${state.info && state.info.mode === "playback"
        ? `${state.info.file} · ${state.info.playing ? "playing" : "paused"}` : "live"} · frame ${m ? m.seq : "–"}`
    : "connecting…";
  status.classList.toggle("live", state.connected);
  const set = (k, v) => { if (view.dataset[k] !== String(v)) view.dataset[k] = v; };
  set("connected", state.connected);
  set("fps", fps.toFixed(1));
  set("bars", $("bars").children.length);
  if (state.marginals) {
    set("seq", m.seq);
    set("predictedSeeker", m.predicted);
    set("trueSeeker", m.truth === null ? "unknown" : m.truth);
  }
  const a = state.activities;
  if (a) {
    set("seq", a.seq);
    set("activities", JSON.stringify(a.agents.map((x) => [x.slot, x.activity, x.target])));
    set("relations", JSON.stringify(a.relations.map((rel) => `${rel.from} ${rel.activity} ${rel.to}`)));
    set("correct", `${a.correct}/${a.scored}`);
  }
  if (state.sceneSeq !== null) {
    set("sceneSeq", state.sceneSeq);
    set("robots", JSON.stringify(state.robots.map((r) => [Math.round(r.x * 1000), Math.round(r.y * 1000)])));
    set("ball", state.ball ? JSON.stringify([Math.round(state.ball.x * 1000), Math.round(state.ball.y * 1000)]) : "");
  }
  requestAnimationFrame(frame);
}

// ---- playback controls (seeker view FILE) -------------------------------------------------

function control(body) {
  return fetch("/control", { method: "POST", body: JSON.stringify(body) });
}

function setUpPlayback() {
  $("controls").classList.add("on");
  const seek = $("seek");
  let dragging = false;
  seek.addEventListener("input", () => { dragging = true; });
  seek.addEventListener("change", () => {
    dragging = false;
    control({ action: "seek", seconds: Number(seek.value) });
  });
  $("play").addEventListener("click", () => {
    control({ action: state.info.playing ? "pause" : "play" });
  });
  setInterval(async () => {
    const info = await (await fetch("/info")).json();
    state.info = info;
    seek.max = info.duration_s;
    if (!dragging) seek.value = info.position_s;
    $("play").textContent = info.playing ? "Pause" : "Play";
    $("position").textContent = `${info.position_s.toFixed(1)} / ${info.duration_s.toFixed(1)} s`;
    view.dataset.playing = info.playing;
    view.dataset.positionS = info.position_s.toFixed(3);
  }, 250);
}

(async () => {
  const info = await (await fetch("/info")).json();
  state.info = info;
  if (info.mode === "playback") setUpPlayback();
  connect(info.ws_port);
  requestAnimationFrame(frame);
})();
