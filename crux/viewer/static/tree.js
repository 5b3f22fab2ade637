// Crux viewer: the element helpers every page uses, and the tree drawn as an indented outline,
// one row per node in reading order. Rows keep text at full size whatever the tree's size (a
// wide top-down layout shrank it or pushed the root off-screen); the drawing fits the pane on load.
"use strict";
const SVG_NS = "http://www.w3.org/2000/svg";
const ROW_H = 30, INDENT = 22, BOX_H = 24, BOX_W = 300;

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
  const width = depth * INDENT + BOX_W + 10, height = nodes.length * ROW_H + 6;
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
