// Crux trace viewer: polls /api/trace, draws the tree coloured by status at the selected tick.
"use strict";
const FT = [["fx", "#d32f2f"], ["fy", "#388e3c"], ["fz", "#1976d2"],
            ["tx", "#f57c00"], ["ty", "#7b1fa2"], ["tz", "#0097a7"]];
const FORCE_FLOOR = 2;  // N: the F/T scale spans at least +-this (not numerical noise at full height)
const $ = (id) => document.getElementById(id);
// /replay?run=R&trial=T&tick=K&node=PATH (links from the campaign page) opens there
const query = new URLSearchParams(location.search);
const RUN = query.get("run") || "0";
const opening = { tick: query.get("tick"), node: query.get("node") };
const state = { trial: query.has("trial") ? Number(query.get("trial")) : null, since: -1, live: false, meta: {}, nodes: [], ticks: [], changes: {},
                blackboard: [], frames: [], failures: [], selected: null, layoutKey: "",
                follow: true, debug: null };  // debug: /api/debug of a live run with breakpoints  // follow: keep the scrubber on the newest tick (live)

const el = svgEl;  // tree.js

async function poll() {
  const trial = state.trial === null ? "" : `&trial=${state.trial}`;
  const res = await fetch(`/api/trace?run=${RUN}&since=${state.since}${trial}`, { cache: "no-store" });
  const data = await res.json();
  state.live = data.live;
  $("live").hidden = !data.live;
  if (!data.nodes) return;  // a live run that has not ticked yet
  const slider = $("scrubber");
  state.trial = data.trial;
  state.meta = data.meta;
  state.nodes = data.nodes;
  state.failures = data.failures;
  state.ticks.push(...data.ticks);
  state.blackboard.push(...data.blackboard);
  state.frames.push(...data.frames);
  for (const c of data.status_changes) (state.changes[c.path] ??= []).push(c);
  if (state.ticks.length) state.since = state.ticks[state.ticks.length - 1].tick;
  fillTrials(data.trials);
  $("title").textContent = `${data.meta.tree || "trace"}${data.meta.task ? " · " + data.meta.task : ""}`;
  slider.max = Math.max(0, state.ticks.length - 1);
  if (opening.tick !== null) {  // the tick a link asked for, once
    const at = state.ticks.findIndex((t) => t.tick >= Number(opening.tick));
    Object.assign(state, { follow: false, selected: opening.node || state.selected });
    slider.value = at < 0 ? slider.max : at;
    opening.tick = null;
  }
  if (state.follow) slider.value = slider.max;
  if (data.live) await pollDebug();
  layout();
  drawMarks();
  drawPlots();
  render();
}

async function pollDebug() {
  const res = await fetch("/api/debug", { cache: "no-store" });
  if (res.ok) state.debug = await res.json();
}

// step, continue, add or remove (a breakpoint at path): the run's debugger answers its state
async function debug(action, path) {
  const res = await fetch("/api/debug", { method: "POST", headers: { "Content-Type": "application/json" },
                                         body: JSON.stringify({ action, path }) });
  if (res.ok) { state.debug = await res.json(); render(); }
}

function showDebug() {
  const d = state.debug;
  $("debug").hidden = !d;
  if (!d) return;
  $("paused").textContent = d.paused_at === null ? "running" : `paused before ${d.paused_at} in tick ${d.tick}`;
  $("step").disabled = $("continue").disabled = d.paused_at === null;
}

function fillTrials(trials) {
  const select = $("trial");
  if (select.options.length === trials.length) return;
  select.replaceChildren(...trials.map((t) => { const o = html("option", t); o.value = t; return o; }));
  select.value = state.trial;
}

function currentTick() {
  const row = state.ticks[Number($("scrubber").value)];
  return row ? row.tick : -1;
}

function statusAt(path, tick) {
  const list = state.changes[path] || [];
  let last = null;
  for (const c of list) { if (c.tick > tick) break; last = c; }
  return last || { new: "INVALID", feedback: "", tick: -1 };
}

function layout() {
  const key = state.nodes.map((n) => n.path).join("|");
  if (key === state.layoutKey) return;
  state.layoutKey = key;
  drawTree($("tree"), state.nodes, null, (n) => { state.selected = n.path; render(); });
}

function drawMarks() {
  const marks = $("marks"), span = Math.max(1, state.ticks.length - 1);
  const index = new Map(state.ticks.map((t, i) => [t.tick, i]));
  marks.replaceChildren();
  for (const f of state.failures) {
    if (!index.has(f.tick)) continue;
    const m = html("span", null, marks, { class: "failure-mark", title: `tick ${f.tick}: ${f.path}: ${f.reason}` });
    m.style.left = `${(100 * index.get(f.tick)) / span}%`;
    m.addEventListener("click", () => {
      Object.assign(state, { follow: false, selected: f.path });
      $("scrubber").value = index.get(f.tick);
      render();
    });
  }
}

function plot(svg, series, floor = 0) {  // series: [[name, colour, values]]; x: tick index
  svg.replaceChildren();
  const w = svg.clientWidth || 400, h = svg.clientHeight || 150, n = state.ticks.length;
  const all = series.flatMap((s) => s[2]).filter((v) => v !== null && Number.isFinite(v));
  if (!all.length || n < 1) return false;
  let lo = Math.min(...all, -floor), hi = Math.max(...all, floor);
  if (hi - lo < 1e-9) { hi += 1; lo -= 1; }
  const X = (i) => 30 + ((w - 40) * i) / Math.max(1, n - 1), Y = (v) => h - 12 - ((h - 20) * (v - lo)) / (hi - lo);
  el("line", { class: "axis", x1: 30, x2: w - 10, y1: Y(0), y2: Y(0) }, svg);
  el("text", { x: 0, y: 10 }, svg).textContent = hi.toPrecision(3);
  el("text", { x: 0, y: h - 12 }, svg).textContent = lo.toPrecision(3);
  series.forEach(([name, colour, values], k) => {
    const pts = values.map((v, i) => (v === null ? null : `${X(i).toFixed(1)},${Y(v).toFixed(1)}`)).filter(Boolean);
    el("polyline", { points: pts.join(" "), fill: "none", stroke: colour, "stroke-width": 1.2 }, svg);
    el("text", { x: w - 10 - 22 * (series.length - k), y: 10, fill: colour }, svg).textContent = name;
  });
  el("line", { class: "cursor", x1: 0, x2: 0, y1: 0, y2: h }, svg);
  svg.dataset.n = n;
  return true;
}

function drawPlots() {
  plot($("plot-ft"), FT.map(([k, c]) => [k, c, state.ticks.map((t) => t[k])]), FORCE_FLOOR);
  const hasQ = state.ticks.some((t) => t.q !== undefined && t.q !== null);
  $("q-caption").textContent = hasQ ? "Q value" : "Q value (none in this trace)";
  plot($("plot-q"), hasQ ? [["q", "#6a1b9a", state.ticks.map((t) => t.q ?? null)]] : []);
}

function moveCursors() {
  const i = Number($("scrubber").value);
  for (const svg of document.querySelectorAll(".plot")) {
    const cursor = svg.querySelector(".cursor");
    if (!cursor) continue;
    const w = svg.clientWidth || 400, n = Number(svg.dataset.n);
    const x = 30 + ((w - 40) * i) / Math.max(1, n - 1);
    cursor.setAttribute("x1", x);
    cursor.setAttribute("x2", x);
  }
}

function showWrist(tick) {
  let frame = null;
  for (const f of state.frames) { if (f.tick > tick) break; frame = f; }
  $("wrist").hidden = !frame;
  $("wrist-none").hidden = !!frame;
  if (frame && $("wrist").dataset.file !== frame.file) {
    $("wrist").src = `/run/${frame.file}?run=${RUN}`;
    $("wrist").dataset.file = frame.file;
    $("wrist").alt = `wrist frame at tick ${frame.tick}`;
  }
}

function render() {
  const tick = currentTick(), row = state.ticks[Number($("scrubber").value)];
  $("tick-label").textContent = row
    ? `tick ${tick} / ${state.ticks[state.ticks.length - 1].tick} · t=${row.tree_time.toFixed(2)} s · sim ${row.sim_time.toFixed(2)} s · root ${row.status}`
    : "no ticks yet";
  for (const g of document.querySelectorAll("#tree .node")) {
    const s = statusAt(g.dataset.path, tick).new;
    const mark = state.debug && state.debug.breakpoints.includes(g.dataset.path) ? " breakpoint" : "";
    const here = state.debug && state.debug.paused_at === g.dataset.path ? " paused-here" : "";
    g.setAttribute("class", `node ${s}${g.dataset.path === state.selected ? " selected" : ""}${mark}${here}`);
    g.dataset.status = s;
  }
  drawFlow($("tree"), state.nodes, state.selected);  // tree.js
  showDebug();
  moveCursors();
  showWrist(tick);
  details(tick);
}

function details(tick) {
  const box = $("details");
  const node = state.nodes.find((n) => n.path === state.selected);
  if (!node) return;
  box.replaceChildren();
  html("h3", node.path, box, { id: "detail-path" });
  if (state.debug) {
    const set = state.debug.breakpoints.includes(node.path);
    html("button", set ? "remove breakpoint" : "add breakpoint", box, { id: "toggle-break", type: "button" })
      .addEventListener("click", () => debug(set ? "remove" : "add", node.path));
  }
  const now = statusAt(node.path, tick);
  const table = html("table", null, box);
  const row = (k, v, id) => { const tr = html("tr", null, table); html("th", k, tr); return html("td", v, tr, id ? { id } : {}); };
  row("type", node.type);
  row("status", now.new, "detail-status").className = `status ${now.new}`;
  if (now.tick >= 0) row("since tick", now.tick);
  if (now.new === "FAILURE") row("reason", now.feedback || "returned FAILURE", "detail-reason");
  else row("feedback", now.feedback || "—", "detail-feedback");
  if (node.params) row("params", node.params);
  if (node.reads) row("reads", JSON.parse(node.reads).join(", ") || "—");
  if (node.writes) row("writes", JSON.parse(node.writes).join(", ") || "—");
  const writes = state.blackboard.filter((b) => b.writer === node.path && b.tick <= tick);
  if (writes.length) {
    html("h4", "blackboard writes", box);
    const t = html("table", null, box);
    for (const b of writes) { const tr = html("tr", null, t); html("td", `tick ${b.tick}`, tr); html("td", b.key, tr); html("td", b.value, tr); }
  }
  const fails = state.failures.filter((f) => f.path === node.path);
  if (fails.length) {
    html("h4", `failures (${fails.length})`, box);
    const list = html("ul", null, box, { id: "detail-failures" });
    for (const f of fails) html("li", `tick ${f.tick} (t=${f.tree_time.toFixed(2)} s): ${f.reason}`, list);
  }
}

$("scrubber").addEventListener("input", (e) => {
  state.follow = Number(e.target.value) >= Number(e.target.max);  // back at the end: follow again
  render();
});
$("trial").addEventListener("change", (e) => {
  Object.assign(state, { trial: Number(e.target.value), since: -1, follow: true, ticks: [], changes: {}, blackboard: [], frames: [], layoutKey: "" });
  poll();
});
$("step").addEventListener("click", () => debug("step"));
$("continue").addEventListener("click", () => debug("continue"));
window.addEventListener("resize", () => { drawPlots(); moveCursors(); });

async function loop() {
  try {
    await poll();
  } catch (err) {  // a live run has ended and its server with it: keep what was received
    $("live").textContent = "ENDED";
    if (state.nodes.length) return;
    $("tick-label").textContent = `trace unavailable: ${err}`;
  }
  if (state.live || !state.nodes.length) setTimeout(loop, 400);
}
loop();
