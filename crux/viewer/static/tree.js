// Crux viewer: the element helpers every page uses, and the tree drawn as an indented outline,
// one row per node in reading order. Rows keep text at full size whatever the tree's size (a
// wide top-down layout shrank it or pushed the root off-screen); the replay's TreeView fits
// it to its pane on load, pans, zooms and collapses subtrees.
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

// The outline's rows: every node's {row, depth} among the nodes shown (a node inside a
// collapsed subtree gets its shown ancestor's), the shown nodes, and the drawing's size.
function outlineLayout(nodes, collapsed = new Set()) {
  const at = new Map(), shown = [];
  let hiddenUnder = null;  // the collapsed node whose subtree is being skipped
  for (const n of nodes) {
    if (hiddenUnder && n.path.startsWith(hiddenUnder.path + "/")) { at.set(n.path, at.get(hiddenUnder.path)); continue; }
    hiddenUnder = collapsed.has(n.path) ? n : null;
    at.set(n.path, { row: shown.length, depth: n.depth });
    shown.push(n);
  }
  const depth = Math.max(0, ...shown.map((n) => n.depth));
  return { at, shown, width: depth * INDENT + BOX_W + FLOW_W + 8, height: shown.length * ROW_H + 6 };
}

// the paths of the nodes that have children (the next node in reading order is inside them)
function parents(nodes) {
  return new Set(nodes.filter((n, i) => nodes[i + 1]?.path.startsWith(n.path + "/")).map((n) => n.path));
}

// Draws the outline into a new <g class="outline"> of `parent`: nodes: [{path, type, depth}]
// in reading order; note(node) -> text drawn at the right end of the box (counts, or "");
// onClick(node). Each node is <g class="node" data-path=...>. With onToggle, a node with
// children has a <g class="toggle"> (▾ open, ▸ collapsed: its subtree is not drawn and its
// box says how many nodes it hides). Returns the layout.
function drawOutline(parent, nodes, note, onClick, collapsed = new Set(), onToggle = null) {
  const lay = outlineLayout(nodes, collapsed), hasKids = parents(nodes);
  const g = svgEl("g", { class: "outline", transform: "translate(4,3)" }, parent);
  g.layout = lay;
  const size = new Map(nodes.map((n) => [n.path, nodes.filter((m) => m.path.startsWith(n.path + "/")).length]));
  for (const n of lay.shown) {  // an elbow from the parent's left edge down to the child
    const cut = n.path.lastIndexOf("/"), up = cut < 0 ? null : lay.at.get(n.path.slice(0, cut));
    if (!up) continue;
    const py = up.row * ROW_H + BOX_H, y = lay.at.get(n.path).row * ROW_H + BOX_H / 2;
    const x = (n.depth - 1) * INDENT + 8;
    svgEl("path", { class: "edge", d: `M${x},${py} V${y} H${n.depth * INDENT}` }, g);
  }
  const toggles = onToggle !== null;
  for (const n of lay.shown) {
    const folded = collapsed.has(n.path);
    const node = svgEl("g", { class: "node INVALID", "data-path": n.path,
                              transform: `translate(${n.depth * INDENT},${lay.at.get(n.path).row * ROW_H})` }, g);
    svgEl("rect", { width: BOX_W, height: BOX_H }, node);
    const name = svgEl("text", { x: toggles ? 20 : 6, y: 16, class: "name" }, node);
    name.textContent = n.path.slice(n.path.lastIndexOf("/") + 1);
    const type = svgEl("text", { x: BOX_W - 6, y: 16, class: "type", "text-anchor": "end" }, node);
    type.textContent = [n.type, note ? note(n) : "", folded ? `+${size.get(n.path)}` : ""].filter(Boolean).join(" · ");
    svgEl("title", {}, node).textContent = n.path;
    node.addEventListener("click", () => onClick(n));
    if (toggles && hasKids.has(n.path)) {
      const t = svgEl("g", { class: "toggle", "data-path": n.path, "data-open": String(!folded) }, node);
      svgEl("rect", { x: 3, y: 5, width: 14, height: 14 }, t);
      svgEl("text", { x: 10, y: 16, "text-anchor": "middle" }, t).textContent = folded ? "▸" : "▾";
      svgEl("title", {}, t).textContent = folded ? `expand (${size.get(n.path)} nodes)` : "collapse";
      t.addEventListener("click", (e) => { e.stopPropagation(); onToggle(n); });
    }
  }
  return lay;
}

// The whole outline at its own size, the svg as large as the drawing (the campaign page).
function drawTree(svg, nodes, note, onClick) {
  svg.replaceChildren();
  const lay = drawOutline(svg, nodes, note, onClick);
  svg.setAttribute("viewBox", `0 0 ${lay.width} ${lay.height}`);
  svg.setAttribute("width", lay.width);
  svg.setAttribute("height", lay.height);
}

// The replay's tree: the outline in a pane it fits on load, panned by dragging, zoomed by the
// wheel (about the pointer) or zoomBy, subtrees collapsed and expanded by their toggles, a
// node revealed (its ancestors opened, centred). The drawing is <g class="viewport"> with
// transform "translate(x,y) scale(k)". On load, subtrees are collapsed from the deepest level
// up until the rows fit the pane at a readable scale (never those holding a path in `keep`).
class TreeView {
  static READABLE = 0.85;  // the least scale fit and reveal use: 13 px names stay >= 11 px

  constructor(svg, note, onClick, onChange) {
    Object.assign(this, { svg, note, onClick, onChange, nodes: [], collapsed: new Set(), x: 0, y: 0, k: 1 });
    this.viewport = svgEl("g", { class: "viewport" }, svg);
    let drag = null;  // {x, y, moved}: a press on the pane; a move past 4 px pans
    svg.addEventListener("pointerdown", (e) => { drag = { x: e.clientX, y: e.clientY, moved: false }; });
    svg.addEventListener("pointermove", (e) => {
      if (!drag || !(e.buttons & 1)) return;
      if (!drag.moved && Math.hypot(e.clientX - drag.x, e.clientY - drag.y) < 4) return;
      if (!drag.moved) svg.setPointerCapture(e.pointerId);
      this.moveTo(this.x + e.clientX - drag.x, this.y + e.clientY - drag.y, this.k);
      Object.assign(drag, { x: e.clientX, y: e.clientY, moved: true });
    });
    svg.addEventListener("pointerup", () => { if (drag?.moved) this.panned = true; drag = null; });
    svg.addEventListener("click", (e) => { if (this.panned) e.stopPropagation(); this.panned = false; }, true);
    svg.addEventListener("wheel", (e) => {
      e.preventDefault();
      const box = svg.getBoundingClientRect();
      this.zoomBy(Math.exp(-e.deltaY * 0.0015), e.clientX - box.left, e.clientY - box.top);
    }, { passive: false });
  }

  setNodes(nodes, keep = []) {
    this.nodes = nodes;
    this.collapsed = this.foldToFit(keep);
    this.draw();
    this.fit();
  }

  // the least folding (deepest levels first) whose rows fit the pane's height when readable
  foldToFit(keep) {
    const room = (this.svg.clientHeight || 400) / TreeView.READABLE, kids = parents(this.nodes);
    const open = (p) => keep.some((k) => k.startsWith(p + "/"));
    const deepest = Math.max(0, ...this.nodes.map((n) => n.depth));
    let folded = new Set();
    for (let d = deepest; d >= 1 && outlineLayout(this.nodes, folded).height > room; d--)
      folded = new Set(this.nodes.filter((n) => n.depth >= d && kids.has(n.path) && !open(n.path)).map((n) => n.path));
    return folded;
  }

  draw() {
    this.viewport.replaceChildren();
    this.layout = drawOutline(this.viewport, this.nodes, this.note, this.onClick, this.collapsed,
                              (n) => this.toggle(n.path));
    this.onChange?.();
  }

  toggle(path) {
    if (!this.collapsed.delete(path)) this.collapsed.add(path);
    this.draw();
  }

  expandAll() { this.collapsed.clear(); this.draw(); }

  moveTo(x, y, k) {
    Object.assign(this, { x, y, k });
    this.viewport.setAttribute("transform", `translate(${x.toFixed(1)},${y.toFixed(1)}) scale(${k.toFixed(3)})`);
  }

  zoomBy(factor, cx = this.svg.clientWidth / 2, cy = this.svg.clientHeight / 2) {
    const k = Math.min(4, Math.max(0.2, this.k * factor));
    this.moveTo(cx - ((cx - this.x) * k) / this.k, cy - ((cy - this.y) * k) / this.k, k);
  }

  // the whole drawing in the pane, or its top (the root) across the pane's width when the
  // whole would be smaller than readable
  fit() {
    const W = this.svg.clientWidth || 600, H = this.svg.clientHeight || 400, { width, height } = this.layout;
    const k = Math.max(TreeView.READABLE, Math.min(1.5, W / width, H / height));
    this.moveTo(Math.max(0, (W - width * k) / 2), height * k <= H ? (H - height * k) / 2 : 0, k);
  }

  // opens the ancestors of `path` and centres its box
  reveal(path) {
    const closed = [...this.collapsed].filter((p) => path.startsWith(p + "/"));
    if (closed.length) { closed.forEach((p) => this.collapsed.delete(p)); this.draw(); }
    const at = this.layout.at.get(path);
    if (!at) return;
    const W = this.svg.clientWidth || 600, H = this.svg.clientHeight || 400, k = Math.max(this.k, 1);
    const cx = 4 + at.depth * INDENT + BOX_W / 2, cy = 3 + at.row * ROW_H + BOX_H / 2;
    this.moveTo(W / 2 - cx * k, H / 2 - cy * k, k);
  }

  // the nodes whose name or path contains `query` (case aside), whole names first
  matches(query) {
    const q = query.trim().toLowerCase();
    if (!q) return [];
    const name = (n) => n.path.slice(n.path.lastIndexOf("/") + 1).toLowerCase();
    const exact = this.nodes.filter((n) => name(n) === q || n.path.toLowerCase() === q);
    return [...exact, ...this.nodes.filter((n) => !exact.includes(n) && n.path.toLowerCase().includes(q))];
  }
}

// The dataflow of the node at `path`: an arc right of the boxes from each node that writes a
// key it reads, and to each node that reads a key it writes (nodes' `reads`/`writes`: JSON
// lists of keys, as the trace records them); a node in a collapsed subtree is reached at its
// shown ancestor. Each arc is <path class="flow in|out"> titled with its keys; drawing again
// replaces the last node's arcs.
function drawFlow(svg, nodes, path) {
  svg.querySelector("g.flow")?.remove();
  const keys = (n, field) => new Set(n[field] ? JSON.parse(n[field]) : []);
  const me = nodes.find((n) => n.path === path);
  const g = svg.querySelector("g.outline");
  if (!me || !g) return;
  const at = g.layout.at;
  const right = Math.max(0, ...g.layout.shown.map((n) => n.depth)) * INDENT + BOX_W;
  const layer = svgEl("g", { class: "flow" }, g);
  const arc = (from, to, cls, shared) => {
    const a = at.get(from.path), b = at.get(to.path);
    if (a.row === b.row) return;  // both inside one collapsed subtree
    const y1 = a.row * ROW_H + BOX_H / 2, y2 = b.row * ROW_H + BOX_H / 2;
    const x1 = a.depth * INDENT + BOX_W, x2 = b.depth * INDENT + BOX_W;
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
