// Crux viewer: the campaign of one evaluation (/api/campaign) or the comparison of two
// (/api/compare). Everything from the runs is set as text (node names and reasons are data).
"use strict";
const $ = (id) => document.getElementById(id);
const PAGE_ROWS = 100;  // rows drawn at once: 1000 rows took 0.6 s to sort and redraw
const page = { trials: [], sort: { key: "seed", dir: 1 }, first: 0 };

// the replay of one trial at its failure; null when the run has no trace of it
function replayUrl(run, t) {
  if (t.replay_tick === null) return null;
  const q = new URLSearchParams({ run, trial: t.index, tick: t.replay_tick });
  if (t.failed_node) q.set("node", t.failed_node);
  return `/replay?${q}`;
}

function fmt(v, digits) { return v === null || v === undefined ? "—" : Number(v).toFixed(digits); }

function drawTable() {
  const text = $("filter").value.trim().toLowerCase(), result = $("result-filter").value;
  const { key, dir } = page.sort;
  const shown = page.trials
    .filter((t) => !result || t.result === result)
    .filter((t) => !text || [t.seed, t.outcome, t.failed_node, t.failure_reason]
      .some((v) => v !== null && String(v).toLowerCase().includes(text)))
    .sort((a, b) => dir * ((a[key] ?? "") < (b[key] ?? "") ? -1 : (a[key] ?? "") > (b[key] ?? "") ? 1 : 0));
  page.first = Math.max(0, Math.min(page.first, (Math.ceil(shown.length / PAGE_ROWS) - 1) * PAGE_ROWS));
  const body = $("trials").tBodies[0];
  body.replaceChildren();
  for (const t of shown.slice(page.first, page.first + PAGE_ROWS)) {
    const url = replayUrl(0, t);
    const tr = html("tr", null, body, { "data-index": t.index, class: url ? "link" : "" });
    html("td", t.seed, tr);
    html("td", t.outcome, tr);
    html("td", t.result, tr, { class: `result ${t.result}` });
    html("td", t.result === "success" ? "" : t.failed_node, tr);
    html("td", t.result === "success" ? "" : t.failure_reason, tr);
    html("td", fmt(t.cycle_time_s, 2), tr, { class: "num" });
    html("td", fmt(t.max_force_n, 1), tr, { class: "num" });
    if (url) tr.addEventListener("click", () => { location.href = url; });
  }
  $("shown").textContent = `${shown.length} of ${page.trials.length} trials`;
  const last = Math.min(shown.length, page.first + PAGE_ROWS);
  $("rows").textContent = shown.length > PAGE_ROWS ? `rows ${page.first + 1}–${last}` : "";
  $("prev").hidden = $("next").hidden = shown.length <= PAGE_ROWS;
  $("prev").disabled = page.first === 0;
  $("next").disabled = last >= shown.length;
  for (const th of $("trials").tHead.rows[0].cells)
    th.dataset.sorted = th.dataset.key === key ? (dir > 0 ? "up" : "down") : "";
}

function histogram(svg, values, bins = 12) {
  svg.replaceChildren();
  const w = svg.clientWidth || 400, h = svg.clientHeight || 150;
  const finite = values.filter((v) => v !== null && Number.isFinite(v));
  if (!finite.length) return;
  let lo = Math.min(...finite), hi = Math.max(...finite);
  if (hi - lo < 1e-9) { lo -= 0.5; hi += 0.5; }
  const counts = new Array(bins).fill(0);
  for (const v of finite) counts[Math.min(bins - 1, Math.floor((bins * (v - lo)) / (hi - lo)))]++;
  const top = Math.max(...counts), bw = (w - 40) / bins;
  counts.forEach((c, i) => {
    const bh = ((h - 30) * c) / top;
    const bar = svgEl("rect", { class: "bar", x: 30 + i * bw + 1, y: h - 16 - bh, width: bw - 2, height: bh, "data-count": c }, svg);
    svgEl("title", {}, bar).textContent = `${c} trial(s) in ${(lo + (i * (hi - lo)) / bins).toPrecision(3)}–${(lo + ((i + 1) * (hi - lo)) / bins).toPrecision(3)}`;
  });
  svgEl("text", { x: 30, y: h - 3 }, svg).textContent = lo.toPrecision(3);
  svgEl("text", { x: w - 10, y: h - 3, "text-anchor": "end" }, svg).textContent = hi.toPrecision(3);
  svgEl("text", { x: 0, y: 12 }, svg).textContent = String(top);
}

function heat(fraction) {  // white to red by the share of trials that failed at the node
  const f = Math.min(1, fraction), g = Math.round(255 - 150 * f);
  return fraction > 0 ? `rgb(239,${g},${g})` : "#eceff1";
}

async function campaignPage() {
  const data = await (await fetch("/api/campaign", { cache: "no-store" })).json();
  page.trials = data.trials;
  const ok = data.trials.filter((t) => t.result === "success").length;
  // silent failures: the tree said SUCCESS, ground truth denies (as report.md counts them)
  const silent = data.trials.filter((t) => t.outcome === "success" && t.result !== "success").length;
  $("title").textContent = `${data.tree || "evaluation"}${data.task ? " · " + data.task : ""}`;
  $("summary").textContent = `${data.trials.length} trials · ${ok} success · ${silent} silent` +
    (data.traced ? "" : " · not traced (no replays: evaluate with --trace)");
  for (const th of $("trials").tHead.rows[0].cells) {
    th.addEventListener("click", () => {
      page.sort = { key: th.dataset.key, dir: page.sort.key === th.dataset.key ? -page.sort.dir : 1 };
      page.first = 0;
      drawTable();
    });
  }
  const refilter = () => { page.first = 0; drawTable(); };
  $("filter").addEventListener("input", refilter);
  $("result-filter").addEventListener("change", refilter);
  $("prev").addEventListener("click", () => { page.first -= PAGE_ROWS; drawTable(); });
  $("next").addEventListener("click", () => { page.first += PAGE_ROWS; drawTable(); });
  drawTable();
  const n = Math.max(1, data.trials.length);
  drawTree($("tree"), data.nodes, (node) => node.failures || node.failed_in
    ? `✗ ${node.failures}` + (node.failed_in > node.failures ? ` (failed in ${node.failed_in})` : "") : "",
  (node) => {
    const first = page.trials.find((t) => t.failed_node === node.path && t.result !== "success");
    const url = first && replayUrl(0, first);
    if (url) location.href = url;
  });
  for (const node of data.nodes) {
    const g = document.querySelector(`#tree .node[data-path="${CSS.escape(node.path)}"]`);
    g.setAttribute("class", node.failures ? "node failed" : "node");
    g.dataset.failures = node.failures;
    g.querySelector("rect").style.fill = heat(node.failures / n);
  }
  histogram($("hist-cycle"), data.trials.map((t) => t.cycle_time_s));
  histogram($("hist-force"), data.trials.map((t) => t.max_force_n));
}

function said(t) {
  return `${t.result} (${t.outcome}${t.failed_node && t.result !== "success" ? " at " + t.failed_node : ""})`;
}

async function comparePage() {
  const data = await (await fetch("/api/compare", { cache: "no-store" })).json();
  const runs = $("runs");
  html("div", `A: ${data.a.run} (${data.a.tree}) · ${data.success.a}/${data.common_seeds} success`, runs, { id: "run-a" });
  html("div", `B: ${data.b.run} (${data.b.tree}) · ${data.success.b}/${data.common_seeds} success`, runs, { id: "run-b" });
  $("summary").textContent = `${data.common_seeds} common seeds · ${data.flipped.length} flipped`;
  // over every trial, not only the common seeds that the lines above count
  $("nodes-title").textContent = `trials failed at each node (all trials: A ${data.trials.a}, B ${data.trials.b})`;
  const nodes = $("nodes").tBodies[0];
  for (const n of data.nodes) {
    const tr = html("tr", null, nodes, { "data-path": n.path });
    html("td", n.path, tr);
    html("td", n.a, tr, { class: "num" });
    html("td", n.b, tr, { class: "num" });
    const d = n.b - n.a;
    html("td", d > 0 ? `+${d}` : d, tr, { class: `num ${d > 0 ? "worse" : d < 0 ? "better" : ""}` });
  }
  $("flipped-title").textContent = `flipped trials (${data.flipped.length})`;
  const flipped = $("flipped").tBodies[0];
  for (const f of data.flipped) {
    const tr = html("tr", null, flipped, { "data-seed": f.seed });
    html("td", f.seed, tr);
    [[0, f.a], [1, f.b]].forEach(([run, t]) => {
      const td = html("td", null, tr);
      const url = replayUrl(run, t);
      if (url) html("a", said(t), td, { href: url, class: `result ${t.result}` });
      else html("span", said(t), td, { class: `result ${t.result}` });
    });
  }
}

if (document.body.dataset.page === "compare") comparePage(); else campaignPage();
