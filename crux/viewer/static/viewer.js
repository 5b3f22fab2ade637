// Crux trace viewer: polls /api/trace, draws the tree coloured by status at the selected tick.
"use strict";
const FT = [["fx", "#d32f2f"], ["fy", "#388e3c"], ["fz", "#1976d2"],
            ["tx", "#f57c00"], ["ty", "#7b1fa2"], ["tz", "#0097a7"]];
const FORCE_FLOOR = 2;  // N: the F/T scale spans at least +-this (not numerical noise at full height)
const NORM = ["|F|", "#424242"];  // the force's magnitude: what the envelope limits (off at first)
const $ = (id) => document.getElementById(id);
// /replay?run=R&trial=T&tick=K&node=PATH (links from the campaign page) opens there
const query = new URLSearchParams(location.search);
const RUN = query.get("run") || "0";
const opening = { tick: query.get("tick"), node: query.get("node") };
const state = { trial: query.has("trial") ? Number(query.get("trial")) : null, since: -1, live: false, meta: {}, nodes: [], ticks: [], changes: {},
                blackboard: [], frames: [], failures: [], selected: null, layoutKey: "",
                follow: true, debug: null,  // follow: keep the scrubber on the newest tick (live); debug: /api/debug of a live run with breakpoints
                hidden: new Set([NORM[0]]), found: null, findQuery: "", findAt: 0, video: null };  // hidden: plot series and lines toggled off

const el = svgEl;  // tree.js
const view = new TreeView($("tree"), null, (n) => { state.selected = n.path; render(); }, () => render());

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
  state.video = data.video || null;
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
  // folded to fit, never over a failure or the node a link opened at
  view.setNodes(state.nodes, [...state.failures.map((f) => f.path), state.selected].filter(Boolean));
  if (state.selected) view.reveal(state.selected);
  const names = [...new Set(state.nodes.map((n) => n.path.slice(n.path.lastIndexOf("/") + 1)))].sort();
  $("node-names").replaceChildren(...names.map((n) => { const o = html("option"); o.value = n; return o; }));
}

// the find box: the first node whose name or path has the text (whole names first); Enter
// again goes to the next; the node is selected, its subtree opened, centred and outlined
function find(next) {
  const q = $("find").value, found = view.matches(q);
  state.findAt = next && q === state.findQuery && found.length ? (state.findAt + 1) % found.length : 0;
  state.findQuery = q;
  $("find-count").textContent = found.length ? `${state.findAt + 1} of ${found.length}` : q.trim() ? "no node matches" : "";
  state.found = found.length ? found[state.findAt].path : null;
  if (state.found) { state.selected = state.found; view.reveal(state.found); }
  render();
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
      view.reveal(f.path);
      render();
    });
  }
}

// series: [[name, colour, values]] (x: tick index); lines: [{name, value, label}], drawn
// across as <line class="limit" data-name data-value> with their label. The scale takes in
// the lines up to OFF_SCALE times the data's span beyond it; a line further out (a 200 N
// envelope over 5 N of contact) is drawn at the edge it lies beyond, classed off-scale.
const OFF_SCALE = 3;
function plot(svg, series, floor = 0, lines = []) {
  svg.replaceChildren();
  const w = svg.clientWidth || 400, h = svg.clientHeight || 150, n = state.ticks.length;
  const all = series.flatMap((s) => s[2]).filter((v) => v !== null && Number.isFinite(v));
  if (!all.length || n < 1) return false;
  const lo0 = Math.min(...all, -floor), hi0 = Math.max(...all, floor), reach = OFF_SCALE * Math.max(hi0 - lo0, 1e-9);
  const near = lines.map((l) => l.value).filter((v) => v >= lo0 - reach && v <= hi0 + reach);
  let lo = Math.min(lo0, ...near), hi = Math.max(hi0, ...near);
  if (hi - lo < 1e-9) { hi += 1; lo -= 1; }
  const X = (i) => 30 + ((w - 40) * i) / Math.max(1, n - 1), Y = (v) => h - 12 - ((h - 20) * (v - lo)) / (hi - lo);
  el("line", { class: "axis", x1: 30, x2: w - 10, y1: Y(0), y2: Y(0) }, svg);
  el("text", { x: 0, y: 10 }, svg).textContent = hi.toPrecision(3);
  el("text", { x: 0, y: h - 12 }, svg).textContent = lo.toPrecision(3);
  for (const l of lines) {
    const off = l.value > hi ? "above" : l.value < lo ? "below" : "", y = Y(Math.min(hi, Math.max(lo, l.value)));
    el("line", { class: `limit ${l.name}${off ? " off-scale" : ""}`, "data-name": l.name, "data-value": l.value, x1: 30, x2: w - 10, y1: y, y2: y }, svg);
    // in the scale: at the left, above the line (below a negative one); off it: at the right
    const label = off
      ? el("text", { class: `limit-label ${l.name}`, x: w - 12, y: off === "above" ? y + 10 : y - 2, "text-anchor": "end" }, svg)
      : el("text", { class: `limit-label ${l.name}`, x: 34, y: l.value < 0 ? y + 10 : y - 2 }, svg);
    label.textContent = off ? `${off === "above" ? "↑" : "↓"} ${l.label} (off the scale)` : l.label;
  }
  series.forEach(([name, colour, values], k) => {
    const pts = values.map((v, i) => (v === null ? null : `${X(i).toFixed(1)},${Y(v).toFixed(1)}`)).filter(Boolean);
    el("polyline", { points: pts.join(" "), fill: "none", stroke: colour, "stroke-width": 1.2, "data-name": name }, svg);
    el("text", { x: w - 10 - 24 * (series.length - k), y: h - 1, fill: colour }, svg).textContent = name;
  });
  el("line", { class: "cursor", x1: 0, x2: 0, y1: 0, y2: h }, svg);
  svg.dataset.n = n;
  return true;
}

const shown = (name) => !state.hidden.has(name);

// the F/T lines and the meta rows they come from (crux/trace_limits.py)
const FT_LIMITS = { contact: "contact_force_n", envelope: "max_force_n" };

// the contact threshold on |fz| (both signs) and the envelope's limit on |F|, as recorded
function ftLines() {
  const m = state.meta, lines = [];
  if (m[FT_LIMITS.contact] !== undefined && shown("contact")) {
    const v = Number(m[FT_LIMITS.contact]);
    lines.push({ name: "contact", value: v, label: `contact |fz| ${v} N` }, { name: "contact", value: -v, label: `contact -${v} N` });
  }
  if (m[FT_LIMITS.envelope] !== undefined && shown("envelope")) {
    const v = Number(m[FT_LIMITS.envelope]);
    lines.push({ name: "envelope", value: v, label: `envelope |F| ${v} N` });
  }
  return lines;
}

// the Q-success check's three thresholds of each q_success node (one set when they agree)
function qLines() {
  const sets = Object.entries(JSON.parse(state.meta.q_thresholds || "{}"));
  const distinct = sets.filter(([, t], i) => sets.findIndex(([, u]) => JSON.stringify(u) === JSON.stringify(t)) === i);
  return distinct.flatMap(([path, t]) => ["success", "high", "low"].map((name) => ({
    name, value: t[name],
    label: `${distinct.length > 1 ? path.slice(path.lastIndexOf("/") + 1) + " " : ""}${name} ${t[name].toFixed(2)}`,
  })));
}

// a checkbox per F/T series and line, made once (the meta says which lines there are)
function ftToggles() {
  const box = $("ft-toggles");
  const names = [...FT.map(([k]) => k), NORM[0],
                 ...Object.keys(FT_LIMITS).filter((n) => state.meta[FT_LIMITS[n]] !== undefined)];
  if (box.dataset.names === names.join(",")) return;
  box.dataset.names = names.join(",");
  box.replaceChildren();
  for (const name of names) {
    const label = html("label", null, box);
    const input = html("input", null, label, { type: "checkbox", "data-name": name });
    input.checked = shown(name);
    label.append(name);
    input.addEventListener("change", () => {
      if (input.checked) state.hidden.delete(name); else state.hidden.add(name);
      drawPlots();
      moveCursors();
    });
  }
}

function drawPlots() {
  ftToggles();
  const norm = state.ticks.map((t) => (t.fx === null || t.fx === undefined ? null : Math.hypot(t.fx, t.fy, t.fz)));
  const series = [...FT.map(([k, c]) => [k, c, state.ticks.map((t) => t[k])]), [...NORM, norm]];
  plot($("plot-ft"), series.filter(([k]) => shown(k)), FORCE_FLOOR, ftLines());
  const hasQ = state.ticks.some((t) => t.q !== undefined && t.q !== null);
  $("q-caption").textContent = hasQ ? "Q value, and the Q-success check's thresholds (λ·R)" : "Q value (none in this trace)";
  plot($("plot-q"), hasQ ? [["q", "#6a1b9a", state.ticks.map((t) => t.q ?? null)]] : [], 0, hasQ ? qLines() : []);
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

// the run's video (crux eval --video: one frame per tick) at the scrubber's tick
function showVideo() {
  const video = $("video");
  $("video-box").hidden = !state.video;
  if (!state.video) return;
  const src = `/run/${state.video}?run=${RUN}`;
  if (video.dataset.src !== src) {
    Object.assign(video.dataset, { src, index: "" });
    video.onloadedmetadata = seekVideo;
    video.src = src;
  }
  seekVideo();
}

function seekVideo() {
  const video = $("video"), i = Number($("scrubber").value);
  if (!Number.isFinite(video.duration) || video.dataset.index === String(i)) return;
  video.dataset.index = i;
  video.dataset.tick = state.ticks[i]?.tick ?? "";
  video.currentTime = Math.min(video.duration, ((i + 0.5) * video.duration) / Math.max(1, state.ticks.length));
}

// every key's last write at or before the tick (the blackboard as the tree saw it after
// that tick); the keys written in the tick itself are marked
function drawBoard(tick) {
  const last = new Map();
  for (const b of state.blackboard) { if (b.tick > tick) break; last.set(b.key, b); }
  const body = $("board-table").tBodies[0];
  body.replaceChildren();
  const keys = [...last.keys()].sort();
  for (const key of keys) {
    const b = last.get(key);
    const tr = html("tr", null, body, { "data-key": key, class: b.tick === tick ? "now" : "" });
    html("td", key, tr);
    html("td", b.value, tr, { class: "value" });
    html("td", b.writer, tr);
    html("td", b.tick, tr, { class: "num" });
  }
  const now = keys.filter((k) => last.get(k).tick === tick).length;
  $("board-title").textContent = tick < 0 ? "blackboard" : `blackboard after tick ${tick}: ${keys.length} keys, ${now} written in this tick`;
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
    const path = g.dataset.path, folded = view.collapsed.has(path);
    // a collapsed node says when a node it hides is FAILURE at the tick, or paused before
    const hides = folded && state.nodes.some((n) => n.path.startsWith(path + "/") &&
      (statusAt(n.path, tick).new === "FAILURE" || state.debug?.paused_at === n.path));
    g.setAttribute("class", `node ${s}${path === state.selected ? " selected" : ""}${path === state.found ? " found" : ""}` +
                   `${mark}${here}${folded ? " collapsed" : ""}${hides ? " hides-failure" : ""}`);
    g.dataset.status = s;
  }
  drawFlow($("tree"), state.nodes, state.selected);  // tree.js
  showDebug();
  moveCursors();
  showWrist(tick);
  showVideo();
  drawBoard(tick);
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
$("find").addEventListener("input", () => find(false));
$("find").addEventListener("keydown", (e) => { if (e.key === "Enter") find(true); });
$("zoom-in").addEventListener("click", () => view.zoomBy(1.25));
$("zoom-out").addEventListener("click", () => view.zoomBy(0.8));
$("fit").addEventListener("click", () => view.fit());
$("expand-all").addEventListener("click", () => view.expandAll());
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
