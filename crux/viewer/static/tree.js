// Crux viewer: the element helpers every page uses, and the tree drawn as an indented outline,
// one row per node in reading order. Rows keep text at full size whatever the tree's size (a
// wide top-down layout shrank it or pushed the root off-screen); the drawing fits the pane on load.
"use strict";
const SVG_NS = "http://www.w3.org/2000/svg";
const ROW_H = 30, INDENT = 22, BOX_H = 24, BOX_W = 300, FLOW_W = 60;  // FLOW_W: room for drawFlow's arcs

// an HTML element whose content is `text` set as text, never as markup (names and reasons
// in a trace are user data)
function html(tag, text, parent, attrs = {}) {
  const e = document.createElement(tag);
  if (text !== undefined && text !== null) e.textContent = String(text);
  for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, v);
  if (parent) parent.appendChild(e);
  return e;
}

function svgEl(tag, attrs, parent) {
  const e = document.createElementNS(SVG_NS, tag);
  for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, v);
  if (parent) parent.appendChild(e);
  return e;
}

// nodes: [{path, type, depth}] in reading order; note(node) -> text drawn at the right end of
// the box (counts, or ""); onClick(node). Each node is <g class="node" data-path=...>.
function drawTree(svg, nodes, note, onClick) {
  svg.replaceChildren();
  const row = new Map(nodes.map((n, i) => [n.path, i]));
  const depth = Math.max(0, ...nodes.map((n) => n.depth));
  const width = depth * INDENT + BOX_W + FLOW_W, height = nodes.length * ROW_H + 6;
  svg.setAttribute("viewBox", `0 0 ${width} ${height}`);
  svg.setAttribute("width", width);
  svg.setAttribute("height", height);
  const g = svgEl("g", { transform: "translate(4,3)" }, svg);
  for (const n of nodes) {  // an elbow from the parent's left edge down to the child
    const cut = n.path.lastIndexOf("/");
    if (cut < 0 || !row.has(n.path.slice(0, cut))) continue;
    const py = row.get(n.path.slice(0, cut)) * ROW_H + BOX_H, y = row.get(n.path) * ROW_H + BOX_H / 2;
    const x = (n.depth - 1) * INDENT + 8;
    svgEl("path", { class: "edge", d: `M${x},${py} V${y} H${n.depth * INDENT}` }, g);
  }
  for (const n of nodes) {
    const node = svgEl("g", { class: "node INVALID", "data-path": n.path,
                              transform: `translate(${n.depth * INDENT},${row.get(n.path) * ROW_H})` }, g);
    svgEl("rect", { width: BOX_W, height: BOX_H }, node);
    const name = svgEl("text", { x: 6, y: 16, class: "name" }, node);
    name.textContent = n.path.slice(n.path.lastIndexOf("/") + 1);
    const type = svgEl("text", { x: BOX_W - 6, y: 16, class: "type", "text-anchor": "end" }, node);
    type.textContent = [n.type, note ? note(n) : ""].filter(Boolean).join(" · ");
    svgEl("title", {}, node).textContent = n.path;
    node.addEventListener("click", () => onClick(n));
  }
}

// The dataflow of the node at `path`: an arc right of the boxes from each node that writes a
// key it reads, and to each node that reads a key it writes (nodes' `reads`/`writes`: JSON
// lists of keys, as the trace records them). Each arc is <path class="flow in|out"> titled
// with its keys; drawing again replaces the last node's arcs.
function drawFlow(svg, nodes, path) {
  svg.querySelector("g.flow")?.remove();
  const keys = (n, field) => new Set(n[field] ? JSON.parse(n[field]) : []);
  const me = nodes.find((n) => n.path === path);
  const g = svg.querySelector("g");
  if (!me || !g) return;
  const row = new Map(nodes.map((n, i) => [n.path, i]));
  const right = Math.max(0, ...nodes.map((n) => n.depth)) * INDENT + BOX_W;
  const layer = svgEl("g", { class: "flow" }, g);
  const arc = (from, to, cls, shared) => {
    const y1 = row.get(from.path) * ROW_H + BOX_H / 2, y2 = row.get(to.path) * ROW_H + BOX_H / 2;
    const x1 = from.depth * INDENT + BOX_W, x2 = to.depth * INDENT + BOX_W;
    const bulge = right + 8 + Math.min(FLOW_W - 14, Math.abs(y2 - y1) / 6);
    const line = svgEl("path", { class: `flow ${cls}`, d: `M${x1},${y1} C${bulge},${y1} ${bulge},${y2} ${x2 + 4},${y2}` }, layer);
    svgEl("title", {}, line).textContent = `${from.path} → ${to.path}: ${shared.join(", ")}`;
  };
  const reads = keys(me, "reads"), writes = keys(me, "writes");
  for (const n of nodes) {
    if (n.path === path) continue;
    const given = [...keys(n, "writes")].filter((k) => reads.has(k));
    if (given.length) arc(n, me, "in", given);
    const taken = [...keys(n, "reads")].filter((k) => writes.has(k));
    if (taken.length) arc(me, n, "out", taken);
  }
}
