/* virtual-borders web page: drawing without a mouse (loaded after app.js, uses its functions).
 * While drawing, the map takes the focus: the arrow keys move a crosshair (a step of
 * kb.step metres, Shift: five steps), Enter or Space adds a corner / point there (or, once the
 * points are done, picks the side to keep off), D is Done (closes the area, ends the line),
 * Backspace removes the last point and Escape cancels. Every move and point is announced in
 * #kb-status (a polite live region), so a screen reader follows along. */
"use strict";

const KB_STEPS_M = [0.05, 0.1, 0.2, 0.25, 0.5, 1, 2, 5, 10];
const KB_FAST = 5;
/* The crosshair, in map metres; shown once the keyboard is used on the map. */
const kb = { x: 0, y: 0, step: 0.25, shown: false };

function kbNiceStep(viewWidthM) {
  const target = viewWidthM / 40;
  let step = KB_STEPS_M[0];
  for (const s of KB_STEPS_M) if (s <= target) step = s;
  return step;
}

function kbSnap(v) { return round4(Math.round(v / kb.step) * kb.step); }

/* Called by startDrawing: the map takes the focus, the crosshair starts at its centre. */
function kbStart(byKeyboard) {
  const m = state.map, [vx, vy, vw, vh] = m.view_box;
  kb.step = kbNiceStep(vw * m.resolution_m);
  const [cx, cy] = toMetres(vx + vw / 2, vy + vh / 2);
  kb.x = kbSnap(cx); kb.y = kbSnap(cy);
  kb.shown = !!byKeyboard;
  $("kb-help").hidden = !byKeyboard; /* still the map's description for a screen reader */
  const svg = $("map");
  svg.setAttribute("tabindex", "0");
  svg.setAttribute("role", "application");
  svg.setAttribute("aria-roledescription", "drawing area");
  svg.setAttribute("aria-describedby", "kb-help");
  kbStatus(byKeyboard ? "Crosshair at " + kbWhere() + "." : "");
  drawCrosshair();
  svg.focus({ preventScroll: !byKeyboard });
}

/* Called by stopDrawing: the map is a picture again, the focus goes back to the tools. */
function kbStop() {
  const svg = $("map"), hadFocus = document.activeElement === svg;
  svg.removeAttribute("tabindex");
  svg.setAttribute("role", "img");
  svg.removeAttribute("aria-roledescription");
  svg.removeAttribute("aria-describedby");
  kb.shown = false;
  kbStatus("");
  drawCrosshair();
  if (hadFocus || document.activeElement === document.body) $("draw-polygon").focus({ preventScroll: true });
}

function kbWhere() { return kb.x.toFixed(2) + ", " + kb.y.toFixed(2) + " m"; }
function kbStatus(text) { $("kb-status").textContent = text; }

function drawCrosshair() {
  const g = $("crosshair");
  g.replaceChildren();
  if (!state.draw || !kb.shown) return;
  const [x, y] = toPixel(kb.x, kb.y), s = 14 / Math.max(pxPerUnit(), 1e-6);
  g.setAttribute("data-x", String(kb.x));
  g.setAttribute("data-y", String(kb.y));
  for (const cls of ["crosshair-halo", "crosshair-line"]) {
    el("path", { d: "M" + (x - s) + " " + y + "H" + (x + s) + "M" + x + " " + (y - s) + "V" + (y + s), class: cls, fill: "none" }, g);
  }
  el("circle", { cx: x, cy: y, r: s * 0.35, class: "crosshair-line", fill: "none" }, g);
}

/* Move by (right, up) steps on the screen: in image pixels, so a rotated map moves as seen. */
function kbMove(right, up) {
  const [px, py] = toPixel(kb.x, kb.y), d = kb.step / state.map.resolution_m;
  const [x, y] = toMetres(px + right * d, py - up * d);
  kb.x = x; kb.y = y;
  kb.shown = true;
  drawCrosshair();
  kbStatus("Crosshair at " + kbWhere() + ".");
}

function kbEnter() {
  const d = state.draw, [px, py] = toPixel(kb.x, kb.y);
  kb.shown = true;
  if (d.phase === "points") {
    addPoint(px, py);
    kbStatus("Point " + d.points.length + " at " + kbWhere() + ". " + kbNext(d));
  } else {
    pickSide(px, py);
    kbStatus("Keep-off side picked at " + kbWhere() + ": see the preview below, then Tab to Name and Save border.");
  }
  drawCrosshair();
}

function kbNext(d) {
  const need = d.kind === "polygon" ? 3 : 2;
  return d.points.length >= need ? "Press D when done." : "At least " + need + " points.";
}

function kbDone() {
  const d = state.draw, need = d.kind === "polygon" ? 3 : 2;
  if (d.phase !== "points") return;
  if (d.points.length < need) { kbStatus("Not yet: " + kbNext(d)); return; }
  pointsDone();
  kbStatus((d.kind === "polygon" ? "Area closed. " : "Line done. ") +
    "Move the crosshair to the side the robot must keep off and press Enter.");
}

function kbKey(ev) {
  const d = state.draw;
  if (!d || ev.altKey || ev.ctrlKey || ev.metaKey) return;
  $("kb-help").hidden = false;
  const n = ev.shiftKey ? KB_FAST : 1;
  const moves = { ArrowLeft: [-n, 0], ArrowRight: [n, 0], ArrowUp: [0, n], ArrowDown: [0, -n] };
  if (moves[ev.key]) kbMove(...moves[ev.key]);
  else if (ev.key === "Enter" || ev.key === " ") kbEnter();
  else if (ev.key === "d" || ev.key === "D") kbDone();
  else if (ev.key === "Backspace" && d.phase === "points" && d.points.length) {
    d.points.pop(); drawSketch(); kbStatus("Removed the last point; " + d.points.length + " left.");
  } else return;
  ev.preventDefault();
}

$("map").addEventListener("keydown", kbKey);
