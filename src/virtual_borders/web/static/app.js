/* virtual-borders web page: see, draw, rename, move, delete borders; undo and redo; watch
 * teaching live. No framework, no build step, no network access beyond this server.
 * Shapes arrive in map metres (REP 103); they are drawn in image pixels: x = column,
 * y = height - row (the map's last row on top, as map_server shows it). */
"use strict";

const PALETTE = ["#d62728", "#1f6fd1", "#e67e00", "#8e44ad", "#138a36", "#a0522d", "#c2185b", "#00838f"];
const SVG_NS = "http://www.w3.org/2000/svg";
const KINDS = {
  polygon: ["Closed area", "The robot stays out of the area inside this shape."],
  separating: ["Dividing line", "The robot stays out of the side that was picked."],
};
const STATES = { start: "Start: waiting", record: "Record: following the pointer", keep_off: "Keep off: pick the side" };
/* Screen pixels: a drag adds a point every DRAG_STEP_PX; a press that moves less is a tap. */
const DRAG_STEP_PX = 8, TAP_SLOP_PX = 6, MAX_POINTS = 400;

const state = {
  token: null, map: null, etag: null, features: [], selected: null,
  view: "prior", posteriorEtag: null, urls: {}, busy: false, timer: null, edits: 0,
  draw: null, /* {kind, points: [[x,y]], phase: "points"|"side"|"preview", keepOff, preview} */
  moving: false, drag: null, live: null, eyesBusy: false, eyesSeq: -1,
};
const $ = (id) => document.getElementById(id);

/* ---- server ------------------------------------------------------------------------- */
function authValue(token) {
  /* fetch refuses header values beyond Latin-1: a non-ASCII token goes percent-encoded. */
  return /^[\x20-\x7e]*$/.test(token) ? token : "pct:" + encodeURIComponent(token);
}

function headers(extra) {
  const h = Object.assign({ Accept: "application/json" }, extra || {});
  if (state.token) h.Authorization = "Bearer " + authValue(state.token);
  return h;
}

async function api(path, options) {
  const opts = Object.assign({}, options || {});
  opts.headers = headers(opts.headers);
  opts.cache = "no-store";
  const resp = await fetch(path, opts);
  if (resp.status === 401) {
    showAuth(true);
    throw new Error("an access token is needed");
  }
  return resp;
}

function jsonOptions(method, body, etag) {
  const h = { "Content-Type": "application/json" };
  if (etag !== undefined) h["If-Match"] = etag || "";
  return { method, headers: h, body: JSON.stringify(body) };
}

async function errorText(resp) {
  try {
    const body = await resp.json();
    return body.detail || body.error || resp.statusText;
  } catch (e) {
    return resp.statusText || String(resp.status);
  }
}

async function imageUrl(path, key) {
  const resp = await api(path);
  if (!resp.ok) throw new Error(await errorText(resp));
  const url = URL.createObjectURL(await resp.blob());
  if (state.urls[key]) URL.revokeObjectURL(state.urls[key]);
  state.urls[key] = url;
  return url;
}

/* ---- geometry ------------------------------------------------------------------------ */
function toPixel(x, y) {
  const m = state.map, o = m.origin;
  const c = Math.cos(o.yaw_rad), s = Math.sin(o.yaw_rad);
  const dx = x - o.x, dy = y - o.y;
  const col = (c * dx + s * dy) / m.resolution_m;
  const row = (-s * dx + c * dy) / m.resolution_m;
  return [col, m.height - row];
}

function toMetres(px, py) {
  const m = state.map, o = m.origin;
  const c = Math.cos(o.yaw_rad), s = Math.sin(o.yaw_rad);
  const col = px * m.resolution_m, row = (m.height - py) * m.resolution_m;
  return [round4(o.x + c * col - s * row), round4(o.y + s * col + c * row)];
}

function round4(v) { return Math.round(v * 1e4) / 1e4; }

function eventPixel(ev) {
  const svg = $("map"), pt = svg.createSVGPoint();
  pt.x = ev.clientX; pt.y = ev.clientY;
  const p = pt.matrixTransform(svg.getScreenCTM().inverse());
  return [p.x, p.y];
}

function ringPath(ring, close) {
  return ring.map((p, i) => {
    const [px, py] = toPixel(p[0], p[1]);
    return (i ? "L" : "M") + px.toFixed(2) + " " + py.toFixed(2);
  }).join("") + (close ? "Z" : "");
}

function geometryPath(g) {
  if (!g) return "";
  if (g.type === "LineString") return ringPath(g.coordinates, false);
  if (g.type === "Polygon") return g.coordinates.map((r) => ringPath(r, true)).join("");
  if (g.type === "MultiPolygon") {
    return g.coordinates.map((p) => p.map((r) => ringPath(r, true)).join("")).join("");
  }
  return "";
}

function el(name, attrs, parent) {
  const node = document.createElementNS(SVG_NS, name);
  for (const [k, v] of Object.entries(attrs)) node.setAttribute(k, v);
  if (parent) parent.appendChild(node);
  return node;
}

function pxPerUnit() {
  const svg = $("map"), vb = svg.viewBox.baseVal;
  return vb && vb.width ? svg.clientWidth / vb.width : 1;
}

/* ---- borders on the map ----------------------------------------------------------------- */
function colorOf(f) { return PALETTE[f.properties.index % PALETTE.length]; }
function fmt(v, unit) { return (Math.round(v * 10) / 10).toLocaleString("en") + "\u00a0" + unit; }
function pct(v) { return Math.round(v * 100) + "\u00a0%"; }
function nameOf(f) { return f.properties.name || f.properties.id; }

function drawBorders() {
  const areas = $("areas"), lines = $("lines"), labels = $("labels");
  areas.replaceChildren(); lines.replaceChildren(); labels.replaceChildren();
  const fontSize = 12 / Math.max(pxPerUnit(), 1e-6);
  for (const f of state.features) {
    const id = f.properties.id, color = colorOf(f), sel = state.selected === id;
    const cls = "border" + (sel ? " selected" : "") + (state.selected && !sel ? " dimmed" : "");
    const area = f.properties.keep_off_area;
    if (area) {
      const a = el("path", { d: geometryPath(area), fill: color, stroke: color,
        "fill-rule": "evenodd", class: cls + " area", "data-id": id }, areas);
      el("title", {}, a).textContent = describe(f);
    }
    const drawn = f.properties.drawn_line;
    if (drawn && f.properties.kind === "separating") {
      el("path", { d: geometryPath(drawn), stroke: color, fill: "none",
        class: cls + " ext", "data-id": id }, lines);
    }
    const line = el("path", { d: geometryPath(f.geometry), stroke: color,
      class: cls + " line", "data-id": id, fill: "none" }, lines);
    el("title", {}, line).textContent = describe(f);
    el("path", { d: geometryPath(f.geometry), class: "hit", "data-id": id }, lines);
    const at = f.properties.label_at || f.properties.keep_off;
    const [lx, ly] = toPixel(at[0], at[1]);
    el("circle", { cx: lx, cy: ly, r: fontSize * 0.95, fill: color, class: cls + " badge", "data-id": id }, labels);
    const label = el("text", { x: lx, y: ly + fontSize * 0.05, "font-size": fontSize,
      class: cls + " label", "data-id": id, "text-anchor": "middle",
      "dominant-baseline": "central" }, labels);
    label.textContent = String(f.properties.index + 1);
  }
  drawHandles();
}

function describe(f) {
  const p = f.properties, kind = (KINDS[p.kind] || [p.kind])[0];
  return kind + " " + nameOf(f) + " · border " + fmt(p.length_m, "m") +
    " · keeps off " + fmt(p.keep_off_area_m2, "m²");
}

function button(text, cls, label, data) {
  const b = document.createElement("button");
  b.type = "button";
  b.className = cls;
  b.textContent = text;
  b.setAttribute("aria-label", label);
  Object.assign(b.dataset, data);
  return b;
}

function cardFor(f) {
  const p = f.properties, [kind, help] = KINDS[p.kind] || [p.kind, ""];
  const li = document.createElement("li");
  li.className = "item" + (state.selected === p.id ? " selected" : "");
  li.dataset.id = p.id;
  const sw = document.createElement("span");
  sw.className = "num";
  sw.style.background = colorOf(f);
  sw.textContent = String(p.index + 1);
  const text = document.createElement("div");
  text.className = "text";
  const title = document.createElement("strong");
  title.className = "name";
  title.textContent = nameOf(f);
  const facts = document.createElement("span");
  facts.className = "facts";
  facts.textContent = kind + " · " + fmt(p.length_m, "m") + " · keeps off " + fmt(p.keep_off_area_m2, "m²");
  const hint = document.createElement("span");
  hint.className = "hint";
  hint.textContent = p.note || help;
  text.append(title, facts, hint);
  const actions = document.createElement("div");
  actions.className = "actions";
  actions.append(
    button("Edit", "ghost edit", "Edit border " + nameOf(f), { id: p.id }),
    button("Delete", "danger delete", "Delete border " + nameOf(f), { id: p.id }),
  );
  li.append(sw, text, actions);
  return li;
}

function render() {
  drawBorders();
  $("list").replaceChildren(...state.features.map(cardFor));
  $("count").textContent = "(" + state.features.length + ")";
  $("empty").hidden = state.features.length > 0;
  $("undo").disabled = state.busy || state.canUndo === false;
  $("redo").disabled = state.busy || state.canRedo === false;
  const f = selectedFeature();
  if (!f) { state.selected = null; state.moving = false; }
  showInfo(f);
  showEditor(f);
  for (const id of ["draw-polygon", "draw-line"]) $(id).disabled = state.busy || !!state.draw;
}

function selectedFeature() { return state.features.find((x) => x.properties.id === state.selected); }

function showInfo(f) {
  const info = $("info");
  info.replaceChildren();
  info.classList.toggle("placeholder", !f);
  if (!f) {
    info.textContent = state.features.length && !state.draw ? "Tap a numbered border to see or change it." : "";
    info.hidden = !info.textContent;
    return;
  }
  info.hidden = false;
  const badge = document.createElement("span");
  badge.className = "num small";
  badge.style.background = colorOf(f);
  badge.textContent = String(f.properties.index + 1);
  const t = document.createElement("span");
  t.textContent = describe(f);
  info.append(badge, t);
}

let editorFor = null;
function showEditor(f) {
  const card = $("edit-card");
  card.hidden = !f || !!state.draw;
  if (!f) { editorFor = null; return; }
  if (editorFor !== f.properties.id + "|" + state.etag) {
    /* Only refill the fields when the border or its version changed (not while typing). */
    const sameBorder = editorFor && editorFor.startsWith(f.properties.id + "|");
    if (!sameBorder || document.activeElement !== $("edit-name") && document.activeElement !== $("edit-note")) {
      $("edit-name").value = f.properties.name || "";
      $("edit-note").value = f.properties.note || "";
    }
    editorFor = f.properties.id + "|" + state.etag;
  }
  $("edit-title").textContent = (KINDS[f.properties.kind] || [""])[0] + " " + nameOf(f);
  $("edit-move").setAttribute("aria-pressed", String(state.moving));
  $("move-hint").hidden = !state.moving;
  for (const id of ["edit-save", "edit-move", "edit-delete"]) $(id).disabled = state.busy;
}

/* ---- moving a vertex ------------------------------------------------------------------------ */
function drawHandles() {
  const g = $("handles");
  g.replaceChildren();
  const f = selectedFeature();
  if (!f || !state.moving) return;
  const r = 9 / Math.max(pxPerUnit(), 1e-6);
  const ring = f.geometry.type === "Polygon" ? f.geometry.coordinates[0].slice(0, -1) : f.geometry.coordinates;
  ring.forEach((p, i) => {
    const [x, y] = state.drag && state.drag.index === i ? state.drag.at : toPixel(p[0], p[1]);
    el("circle", { cx: x, cy: y, r, class: "handle", "data-index": i, fill: colorOf(f) }, g);
  });
}

function featurePoints(f) {
  return f.geometry.type === "Polygon" ? f.geometry.coordinates[0].slice(0, -1) : f.geometry.coordinates.slice();
}

async function finishDrag() {
  const d = state.drag, f = selectedFeature();
  state.drag = null;
  if (!d || !f || !d.moved) { drawHandles(); return; }
  const points = featurePoints(f);
  points[d.index] = toMetres(d.at[0], d.at[1]);
  await edit("PATCH", borderUrl(f.properties.id), { points },
    () => "Moved a point of " + nameOf(f));
}

/* ---- drawing a new border ------------------------------------------------------------------- */
function startDrawing(kind, byKeyboard) {
  state.selected = null; state.moving = false;
  state.draw = { kind, points: [], phase: "points", keepOff: null, preview: null };
  $("mapbox").classList.add("drawing");
  $("draw-bar").hidden = false;
  $("save-card").hidden = true;
  render();
  drawSketch();
  kbStart(byKeyboard); /* keyboard.js: the map takes the focus, arrows move a crosshair */
}

function stopDrawing() {
  state.draw = null;
  $("mapbox").classList.remove("drawing");
  $("draw-bar").hidden = true;
  $("save-card").hidden = true;
  $("preview").replaceChildren();
  $("sketch").replaceChildren();
  render();
  kbStop();
}

function drawHint() {
  const d = state.draw;
  if (!d) return "";
  if (d.phase === "points") {
    return d.kind === "polygon"
      ? "Tap the corners of the area (" + d.points.length + " so far, at least 3), then Done."
      : "Tap points along the line or drag it (" + d.points.length + " so far, at least 2), then Done.";
  }
  return "Now tap the side the robot must keep off.";
}

function drawSketch() {
  const g = $("sketch"), d = state.draw;
  g.replaceChildren();
  $("draw-hint").textContent = drawHint();
  if (!d) return;
  $("draw-back").disabled = d.phase !== "points" || !d.points.length;
  const need = d.kind === "polygon" ? 3 : 2;
  $("draw-done").disabled = d.phase !== "points" || d.points.length < need;
  $("draw-done").hidden = d.phase !== "points";
  if (d.points.length) {
    const close = d.kind === "polygon" && d.points.length >= 3;
    el("path", { d: ringPath(d.points, close), class: "sketch-line", fill: "none" }, g);
  }
  const r = 5 / Math.max(pxPerUnit(), 1e-6);
  d.points.forEach((p) => {
    const [x, y] = toPixel(p[0], p[1]);
    el("circle", { cx: x, cy: y, r, class: "sketch-point" }, g);
  });
  if (d.keepOff) {
    const [x, y] = toPixel(d.keepOff[0], d.keepOff[1]);
    el("circle", { cx: x, cy: y, r: r * 1.4, class: "keep-off-point" }, g);
  }
  drawCrosshair();
}

function addPoint(px, py) {
  const d = state.draw;
  if (d.points.length >= MAX_POINTS) { toast("That is enough points: press Done."); return; }
  d.points.push(toMetres(px, py));
  drawSketch();
}

function pointsDone() {
  const d = state.draw;
  d.phase = "side";
  drawSketch();
}

async function pickSide(px, py) {
  const d = state.draw;
  d.keepOff = toMetres(px, py);
  d.phase = "preview";
  drawSketch();
  const body = { kind: d.kind, points: d.points, keep_off: d.keepOff, name: $("new-name").value };
  $("save-card").hidden = false;
  $("preview-error").hidden = true;
  $("preview-warning").hidden = true;
  $("preview-facts").textContent = "Working out what it keeps off…";
  $("save-border").disabled = true;
  try {
    const resp = await api("/api/preview", jsonOptions("POST", body));
    if (!state.draw) return;
    if (!resp.ok) {
      d.preview = null;
      $("preview").replaceChildren();
      $("preview-facts").textContent = "";
      showPreviewError(await errorText(resp));
      return;
    }
    d.preview = await resp.json();
    showPreview(d.preview);
  } catch (e) {
    showPreviewError("Not done: " + e.message);
  }
}

function showPreviewError(text) {
  const p = $("preview-error");
  p.textContent = "This border cannot be made: " + text + ". Tap another spot to pick the side.";
  p.hidden = false;
  state.draw.phase = "side";
  drawSketch();
}

function showPreview(pv) {
  const g = $("preview");
  g.replaceChildren();
  if (pv.outline) el("path", { d: geometryPath(pv.outline), class: "preview-area", "fill-rule": "evenodd" }, g);
  el("path", { d: geometryPath(pv.drawn_line), class: "preview-line", fill: "none" }, g);
  $("preview-facts").textContent = "Keeps off " + fmt(pv.area_m2, "m²") + ", " + pct(pv.free_share) +
    " of the free space.";
  const w = $("preview-warning");
  w.hidden = !pv.warning;
  w.textContent = pv.warning ? "Warning: " + pv.warning.message + "." : "";
  $("save-border").disabled = false;
  state.draw.phase = "side"; /* another tap picks the side again */
  $("draw-hint").textContent = "Check the shaded area. Tap elsewhere to pick the other side, or save.";
}

async function saveDrawn() {
  const d = state.draw;
  if (!d || !d.preview) return;
  const body = { kind: d.kind, points: d.points, keep_off: d.keepOff, name: $("new-name").value.trim() };
  const ok = await edit("POST", "/api/borders", body, (b) => "Saved border " + (body.name || b.added.id));
  if (ok) { $("new-name").value = ""; stopDrawing(); }
}

/* ---- pointer input on the map ------------------------------------------------------------- */
let press = null;
function onPointerDown(ev) {
  if (ev.button !== undefined && ev.button > 0) return;
  const handle = ev.target.closest && ev.target.closest(".handle");
  if (handle && state.moving) {
    ev.preventDefault();
    $("map").setPointerCapture(ev.pointerId);
    state.drag = { index: Number(handle.dataset.index), at: eventPixel(ev), moved: false };
    return;
  }
  if (!state.draw) return;
  ev.preventDefault();
  press = { x: ev.clientX, y: ev.clientY, lastX: ev.clientX, lastY: ev.clientY, drag: false, id: ev.pointerId };
  $("map").setPointerCapture(ev.pointerId);
}

function onPointerMove(ev) {
  if (state.drag) {
    state.drag.at = eventPixel(ev);
    state.drag.moved = true;
    drawHandles();
    return;
  }
  if (!press || !state.draw || press.id !== ev.pointerId) return;
  const d = state.draw;
  const moved = Math.hypot(ev.clientX - press.x, ev.clientY - press.y);
  if (!press.drag && moved > TAP_SLOP_PX && d.phase === "points" && d.kind === "separating") {
    press.drag = true;
    if (!d.points.length) addPoint(...eventPixelAt(press.x, press.y));
  }
  if (press.drag && Math.hypot(ev.clientX - press.lastX, ev.clientY - press.lastY) >= DRAG_STEP_PX) {
    press.lastX = ev.clientX; press.lastY = ev.clientY;
    addPoint(...eventPixel(ev));
  }
}

function eventPixelAt(clientX, clientY) { return eventPixel({ clientX, clientY }); }

function onPointerUp(ev) {
  if (state.drag) { finishDrag(); return; }
  if (!press || !state.draw || press.id !== ev.pointerId) return;
  const d = state.draw, wasDrag = press.drag;
  press = null;
  if (wasDrag) {
    addPoint(...eventPixel(ev));
    if (d.points.length >= 2) pointsDone();
    return;
  }
  const [px, py] = eventPixel(ev);
  if (d.phase === "points") addPoint(px, py);
  else pickSide(px, py);
}

/* ---- following the store ---------------------------------------------------------------- */
function setStatus(text, ok) {
  const s = $("status");
  s.textContent = text;
  s.classList.toggle("bad", !ok);
}

function accept(etag, collection) {
  state.etag = etag;
  state.features = collection.features;
  const props = collection.properties || {};
  state.canUndo = props.can_undo;
  state.canRedo = props.can_redo;
  render();
  if (state.view === "posterior") refreshPosterior().catch((e) => toast(e.message));
}

async function poll() {
  clearTimeout(state.timer);
  const edits = state.edits;
  try {
    const h = state.etag ? { "If-None-Match": state.etag } : {};
    const resp = await api("/api/borders", { headers: h });
    const fresh = edits === state.edits; /* an edit answered meanwhile knows better */
    if (resp.status === 200 && fresh && !state.drag) accept(resp.headers.get("ETag"), await resp.json());
    else if (resp.status !== 304 && resp.status !== 200) throw new Error(await errorText(resp));
    setStatus("Live · " + new Date().toLocaleTimeString("en-GB"), true);
    if (state.bannerKind === "offline") $("banner").hidden = true;
  } catch (e) {
    setStatus("Offline · retrying", false);
    banner("Cannot read the borders: " + e.message, "offline");
  }
  clearTimeout(state.timer); /* one chain of polls, however many were started */
  state.timer = setTimeout(poll, (state.map ? state.map.poll_interval_s : 1) * 1000);
}

async function refreshPosterior() {
  if (state.posteriorEtag === state.etag) { showImage(state.urls.posterior); return; }
  const etag = state.etag;
  const url = await imageUrl("/api/posterior.png", "posterior");
  state.posteriorEtag = etag;
  if (state.view === "posterior") showImage(url);
}

function showImage(url) { $("map-image").setAttribute("href", url); }

/* ---- changes ------------------------------------------------------------------------- */
/* The query form reaches every id, even "." and "..", which a URL path cannot carry. */
function borderUrl(id) { return "/api/borders?id=" + encodeURIComponent(id); }

const CONFLICT = "Someone else changed the borders meanwhile, so your change was not saved. " +
  "The page now shows the latest borders: check them and try again.";

async function edit(method, path, body, doneText) {
  if (state.busy) return false;
  clearMessage();
  state.busy = true;
  render();
  let ok = false;
  try {
    const opts = body === null
      ? { method, headers: { "If-Match": state.etag || "" } }
      : jsonOptions(method, body, state.etag);
    const resp = await api(path, opts);
    state.edits += 1;
    if (resp.ok) {
      const answer = await resp.json();
      accept(answer.etag, answer.borders);
      toast(doneText(answer));
      ok = true;
    } else if (resp.status === 412) {
      banner(CONFLICT);
      toast(CONFLICT);
      state.etag = null;
    } else {
      toast("Not done: " + await errorText(resp));
    }
  } catch (e) {
    toast("Not done: " + e.message);
  } finally {
    state.busy = false;
    render();
    poll();
  }
  return ok;
}

async function deleteBorder(id) {
  const f = state.features.find((x) => x.properties.id === id);
  if (!f) return;
  const dialog = $("confirm");
  $("confirm-text").textContent = "Delete border “" + nameOf(f) + "”? Undo brings it back.";
  const answer = await new Promise((resolve) => {
    dialog.addEventListener("close", () => resolve(dialog.returnValue), { once: true });
    dialog.returnValue = "cancel";
    dialog.showModal();
  });
  if (answer !== "ok") return;
  await edit("DELETE", borderUrl(id), null, () => "Deleted border " + nameOf(f));
}

function saveName() {
  const f = selectedFeature();
  if (!f) return;
  const body = { name: $("edit-name").value.trim(), note: $("edit-note").value.trim() };
  edit("PATCH", borderUrl(f.properties.id), body,
    () => "Saved the name " + (body.name || f.properties.id));
}

function undo() { edit("POST", "/api/borders/undo", null, (a) => "Undone" + changeText(a.undone)); }
function redo() { edit("POST", "/api/borders/redo", null, (a) => "Redone" + changeText(a.redone)); }
function changeText(c) { return c && c.description ? ": " + c.description : ""; }

/* ---- live teaching view --------------------------------------------------------------------- */
async function followLive() {
  for (;;) {
    try {
      const resp = await api("/api/live", { headers: { Accept: "text/event-stream" } });
      if (!resp.ok || !resp.body) throw new Error(await errorText(resp));
      const reader = resp.body.pipeThrough(new TextDecoderStream()).getReader();
      let buffer = "";
      for (;;) {
        const { value, done } = await reader.read();
        if (done) break;
        buffer += value;
        let cut;
        while ((cut = buffer.indexOf("\n\n")) >= 0) {
          const block = buffer.slice(0, cut);
          buffer = buffer.slice(cut + 2);
          const data = block.split("\n").filter((l) => l.startsWith("data:")).map((l) => l.slice(5)).join("\n");
          if (data) showLive(JSON.parse(data));
        }
      }
    } catch (e) {
      $("live-state-text").textContent = "Lost the robot · retrying";
    }
    await new Promise((r) => setTimeout(r, 1000));
  }
}

function showLive(u) {
  state.live = u;
  const [r, g, b] = u.led.rgb.map((v) => Math.round(v * 255));
  $("live-led").style.background = "rgb(" + r + "," + g + "," + b + ")";
  $("live-state").dataset.state = u.state;
  $("live-state-text").textContent = (STATES[u.state] || u.state) + " · LED " + u.led.name;
  const facts = [];
  if (u.pose) facts.push("Robot at " + u.pose.x.toFixed(2) + ", " + u.pose.y.toFixed(2) + " m");
  if (u.recording.length > 1) facts.push("recorded " + fmt(pathLength(u.recording), "m"));
  if (u.last_spot) facts.push("last spot " + u.last_spot[0].toFixed(2) + ", " + u.last_spot[1].toFixed(2) + " m");
  $("live-facts").textContent = facts.join(" · ");
  drawRobot(u);
  refreshEyes(u.seq);
}

function pathLength(pts) {
  let s = 0;
  for (let i = 1; i < pts.length; i++) s += Math.hypot(pts[i][0] - pts[i - 1][0], pts[i][1] - pts[i - 1][1]);
  return s;
}

function drawRobot(u) {
  const g = $("robot");
  g.replaceChildren();
  const unit = 1 / Math.max(pxPerUnit(), 1e-6);
  if (u.path.length > 1) el("path", { d: ringPath(u.path, false), class: "robot-path", fill: "none" }, g);
  if (u.recording.length > 1) el("path", { d: ringPath(u.recording, false), class: "robot-recording", fill: "none" }, g);
  if (u.last_spot) {
    const [sx, sy] = toPixel(u.last_spot[0], u.last_spot[1]);
    el("circle", { cx: sx, cy: sy, r: 5 * unit, class: "robot-spot" }, g);
  }
  if (u.pose) {
    const [x, y] = toPixel(u.pose.x, u.pose.y);
    const a = state.map.origin.yaw_rad - u.pose.yaw_rad; /* SVG y points down */
    const s = 9 * unit;
    const pts = [[1.3, 0], [-0.8, 0.75], [-0.8, -0.75]].map(([px, py]) =>
      (x + s * (px * Math.cos(a) - py * Math.sin(a))).toFixed(2) + "," + (y + s * (px * Math.sin(a) + py * Math.cos(a))).toFixed(2));
    const [r, gg, b] = u.led.rgb.map((v) => Math.round(v * 255));
    el("polygon", { points: pts.join(" "), class: "robot-pose", fill: "rgb(" + r + "," + gg + "," + b + ")" }, g);
  }
}

async function refreshEyes(seq) {
  if (state.eyesBusy || seq === state.eyesSeq) return;
  state.eyesBusy = true;
  try {
    const resp = await api("/api/live/eyes.jpg");
    if (resp.ok) {
      const url = URL.createObjectURL(await resp.blob());
      if (state.urls.eyes) URL.revokeObjectURL(state.urls.eyes);
      state.urls.eyes = url;
      $("eyes").src = url;
      $("eyes").hidden = false;
      state.eyesSeq = seq;
    }
  } catch (e) { /* the next update tries again */ } finally {
    state.eyesBusy = false;
  }
}

/* ---- small UI pieces ----------------------------------------------------------------- */
let toastTimer = null;
function toast(text) {
  const t = $("toast");
  t.textContent = text;
  t.hidden = false;
  clearTimeout(toastTimer);
  toastTimer = setTimeout(() => { t.hidden = true; }, 5000);
}

function banner(text, kind) {
  const b = $("banner");
  b.textContent = text;
  b.hidden = false;
  state.bannerKind = kind || "message";
}

function clearMessage() {
  if (state.bannerKind === "message") $("banner").hidden = true;
}

function showAuth(show) { $("auth").hidden = !show; }

function select(id) {
  if (state.draw) return;
  state.selected = state.selected === id ? null : id;
  state.moving = false;
  render();
}

function setView(view) {
  state.view = view;
  $("view-prior").setAttribute("aria-pressed", String(view === "prior"));
  $("view-posterior").setAttribute("aria-pressed", String(view === "posterior"));
  if (view === "prior") showImage(state.urls.prior);
  else refreshPosterior().catch((e) => toast(e.message));
}

function bind() {
  $("list").addEventListener("click", (ev) => {
    const del = ev.target.closest("button.delete");
    if (del) { deleteBorder(del.dataset.id); return; }
    const ed = ev.target.closest("button.edit");
    if (ed) { state.selected = ed.dataset.id; state.moving = false; render(); $("edit-name").focus(); return; }
    const li = ev.target.closest("li.item");
    if (li) select(li.dataset.id);
  });
  const map = $("map");
  map.addEventListener("pointerdown", onPointerDown);
  map.addEventListener("pointermove", onPointerMove);
  map.addEventListener("pointerup", onPointerUp);
  map.addEventListener("pointercancel", () => { press = null; state.drag = null; drawHandles(); });
  map.addEventListener("click", (ev) => {
    if (state.draw || state.moving) return;
    const node = ev.target.closest("[data-id]");
    select(node ? node.dataset.id : null);
  });
  $("undo").addEventListener("click", undo);
  $("redo").addEventListener("click", redo);
  /* a click without a pointer (detail 0) is Enter or Space on the button: keyboard drawing */
  $("draw-polygon").addEventListener("click", (ev) => startDrawing("polygon", ev.detail === 0));
  $("draw-line").addEventListener("click", (ev) => startDrawing("separating", ev.detail === 0));
  $("draw-back").addEventListener("click", () => { state.draw.points.pop(); drawSketch(); });
  $("draw-done").addEventListener("click", pointsDone);
  $("draw-cancel").addEventListener("click", stopDrawing);
  $("save-cancel").addEventListener("click", stopDrawing);
  $("save-border").addEventListener("click", saveDrawn);
  $("pick-again").addEventListener("click", () => {
    state.draw.phase = "side"; $("preview").replaceChildren(); $("save-border").disabled = true; drawSketch();
  });
  $("edit-save").addEventListener("click", saveName);
  $("edit-delete").addEventListener("click", () => { if (state.selected) deleteBorder(state.selected); });
  $("edit-close").addEventListener("click", () => select(null));
  $("edit-move").addEventListener("click", () => { state.moving = !state.moving; render(); });
  $("view-prior").addEventListener("click", () => setView("prior"));
  $("view-posterior").addEventListener("click", () => setView("posterior"));
  document.addEventListener("keydown", (ev) => {
    if (ev.key === "Escape" && state.draw) stopDrawing();
  });
  $("auth").addEventListener("submit", (ev) => {
    ev.preventDefault();
    state.token = $("token").value.trim() || null;
    sessionStorage.setItem("vborders-token", state.token || "");
    showAuth(false);
    start();
  });
  window.addEventListener("resize", () => { drawBorders(); drawSketch(); if (state.live) drawRobot(state.live); });
}

function readToken() {
  const m = /(?:^|[#&])token=([^&]+)/.exec(location.hash);
  if (m) {
    sessionStorage.setItem("vborders-token", decodeURIComponent(m[1]));
    history.replaceState(null, "", location.pathname + location.search);
  }
  state.token = sessionStorage.getItem("vborders-token") || null;
}

async function start() {
  try {
    const resp = await api("/api/map");
    if (!resp.ok) throw new Error(await errorText(resp));
    state.map = await resp.json();
    const m = state.map, svg = $("map"), img = $("map-image");
    svg.setAttribute("viewBox", m.view_box.join(" "));
    img.setAttribute("width", m.width);
    img.setAttribute("height", m.height);
    showImage(await imageUrl(m.image, "prior"));
    document.title = "Virtual borders" + (m.name ? " · " + m.name : "");
    poll();
    if (m.live) { $("live").hidden = false; followLive(); }
  } catch (e) {
    setStatus("Offline", false);
    banner("Cannot open the map: " + e.message, "offline");
  }
}

readToken();
bind();
start();
