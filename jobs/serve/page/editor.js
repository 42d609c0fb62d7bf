// hv serve's editor page (docs/serve.md). Every view is rendered by the server with hv's
// own splatter; every action the page applies is a job step, run by hv's job runner.
'use strict';

const token = new URLSearchParams(location.search).get('token') || '';
const $ = (id) => document.getElementById(id);

const ui = {
  state: null,
  frame: 0,
  camera: 'virtual',
  virtual: null,        // {eye, target, fov}
  strokes: [],          // {role: object|background|roi, view, frame, points}
  drawing: null,
  dragging: null,
  lastView: null,       // the view the shown image was rendered with
  rendering: false,
  again: false,
  playing: null,
};

async function api(path, body) {
  const init = { method: body === undefined ? 'GET' : 'POST', headers: { 'X-HV-Token': token } };
  if (body !== undefined) {
    init.headers['Content-Type'] = 'application/json';
    init.body = JSON.stringify(body);
  }
  const res = await fetch(path, init);
  if (!res.ok) {
    let msg = res.status + ' ' + res.statusText;
    try { msg = (await res.json()).error; } catch (e) { /* not JSON */ }
    throw new Error(msg);
  }
  return res;
}
const apiJson = async (path, body) => (await api(path, body)).json();

function say(text, isError) {
  const m = $('message');
  m.textContent = text;
  m.className = isError ? 'error' : '';
}

// --- busy indicator: shown with the step's name when something takes over 0.3 s; the
// server's progress arrives as server-sent events (/api/events) while it is shown.
let busyTimer = null, progressEvents = null;
function showProgress(p) {
  if (p.busy && p.what) {
    $('spinner-what').textContent = p.what + (p.total ? ` ${p.done}/${p.total} ${p.unit || ''}` : '');
  }
  $('cancel').hidden = !(p.busy && p.cancellable);
}
function busy(what) {
  clearTimeout(busyTimer);
  busyTimer = setTimeout(() => {
    $('spinner-what').textContent = what;
    $('spinner').hidden = false;
    if (progressEvents) progressEvents.close();
    progressEvents = new EventSource('/api/events?token=' + encodeURIComponent(token));
    progressEvents.onmessage = (e) => { try { showProgress(JSON.parse(e.data)); } catch (err) { /* a partial event */ } };
    // The action's own request reports errors; a lost stream only stops the updates.
    progressEvents.onerror = () => { if (progressEvents) progressEvents.close(); progressEvents = null; };
  }, 300);
}
function idle() {
  clearTimeout(busyTimer);
  if (progressEvents) progressEvents.close();
  progressEvents = null;
  $('spinner').hidden = true;
  $('cancel').hidden = true;
}
async function cancelRunning() {
  try {
    const out = await apiJson('/api/cancel', {});
    if (out.cancelling) $('spinner-what').textContent = 'cancelling...';
  } catch (e) { say('cancel: ' + e.message, true); }
}

// --- cameras: x right, y down, z forward (render.splat's matrix camera)
const sub = (a, b) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
const add = (a, b) => [a[0] + b[0], a[1] + b[1], a[2] + b[2]];
const mul = (a, s) => [a[0] * s, a[1] * s, a[2] * s];
const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
const norm = (a) => mul(a, 1 / Math.hypot(a[0], a[1], a[2]));

function basis(v) {
  const f = norm(sub(v.target, v.eye));
  let r = cross(f, [0, 1, 0]);
  if (Math.hypot(...r) < 1e-6) r = [1, 0, 0];
  r = norm(r);
  const d = cross(f, r);
  return { f, r, d };
}

function captureCamera(name) { return ui.state.cameras.find((c) => c.name === name); }

function viewSize(aspectW, aspectH) {
  const w = Number($('size').value);
  return [w, Math.max(1, Math.round(w * aspectH / aspectW))];
}

// The view to render: a capture camera at the page's size, or the virtual camera.
function currentView(scale) {
  scale = scale || 1;
  if (ui.camera !== 'virtual') {
    const c = captureCamera(ui.camera);
    const [w, h] = viewSize(c.width, c.height);
    return { camera: c.name, width: Math.round(w * scale), height: Math.round(h * scale) };
  }
  const c0 = ui.state.cameras[0];
  const [w0, h0] = c0 ? viewSize(c0.width, c0.height) : viewSize(4, 3);
  const w = Math.round(w0 * scale), h = Math.round(h0 * scale);
  const v = ui.virtual;
  const { r, d, f } = basis(v);
  const R = [r, d, f];
  const t = R.map((row) => -dot(row, v.eye));
  const fpx = (w / 2) / Math.tan((v.fov * Math.PI / 180) / 2);
  const K = [fpx, 0, (w - 1) / 2, 0, fpx, (h - 1) / 2, 0, 0, 1];
  const Rt = [r[0], r[1], r[2], t[0], d[0], d[1], d[2], t[1], f[0], f[1], f[2], t[2]];
  return { K: K.map(round6), world_to_camera: Rt.map(round6), width: w, height: h };
}
const round6 = (x) => Math.round(x * 1e6) / 1e6;

// The virtual camera starts where a capture camera is, looking at the scene's centre.
function virtualFrom(camName) {
  const b = ui.state.bounds;
  const centre = [(b[0] + b[3]) / 2, (b[1] + b[4]) / 2, (b[2] + b[5]) / 2];
  const c = captureCamera(camName);
  if (!c) return { eye: add(centre, [0, 1, 4]), target: centre, fov: 60 };
  const M = c.world_to_camera;
  const R = [[M[0], M[1], M[2]], [M[4], M[5], M[6]], [M[8], M[9], M[10]]];
  const t = [M[3], M[7], M[11]];
  const eye = [0, 1, 2].map((i) => -(R[0][i] * t[0] + R[1][i] * t[1] + R[2][i] * t[2]));
  const fwd = [R[2][0], R[2][1], R[2][2]];
  const dist = Math.max(0.5, dot(sub(centre, eye), fwd));
  const fov = 2 * Math.atan((c.width / 2) / c.K[0]) * 180 / Math.PI;
  return { eye, target: add(eye, mul(fwd, dist)), fov };
}

// --- rendering
function sameView(a, b) { return JSON.stringify(a) === JSON.stringify(b); }

async function render(scale) {
  if (ui.rendering) { ui.again = scale || 1; return; }
  ui.rendering = true;
  const view = currentView(scale);
  const sel = $('selection').value;
  let mode = $('mode').value;
  if ((mode === 'selection' || mode === 'mask') && !sel) mode = 'plain';
  let path = '/api/view', body = { frame: ui.frame, view, mode };
  if (mode === 'selection' || mode === 'mask') body.selection = sel;
  if (scale && scale !== 1) body.draft = true;  // while the camera moves: half size, fewer samples
  if (ui.pendingEdit) {  // an edit's result, before it is applied
    path = '/api/preview_edit';
    body = { frame: ui.frame, view, step: { op: ui.pendingEdit.op, options: ui.pendingEdit.options } };
  }
  try {
    const res = await api(path, body);
    const blob = await res.blob();
    const img = $('view');
    const url = URL.createObjectURL(blob);
    await new Promise((ok) => { img.onload = ok; img.src = url; });
    const full = currentView(1);
    img.style.width = full.width + 'px';
    img.style.height = full.height + 'px';
    ui.lastView = scale && scale !== 1 ? null : view;
    $('render-ms').textContent = `${res.headers.get('X-HV-Render-Ms')} ms`;
    sizePaint(full.width, full.height);
    drawStrokes();
  } catch (e) {
    say((ui.pendingEdit ? 'preview (Apply still applies it): ' : 'view: ') + e.message, true);
  } finally {
    ui.rendering = false;
    if (ui.again) { const s = ui.again; ui.again = false; render(s); }
  }
}

// --- painting
function sizePaint(w, h) {
  const c = $('paint');
  if (c.width !== w || c.height !== h) { c.width = w; c.height = h; }
}
const colours = { object: '#ff4040', background: '#4090ff', roi: '#40ff70', slice: '#ffd24a',
                  marquee: '#ffffff', lasso: '#ffffff', brush: '#ffffff' };
const selectTools = ['marquee', 'lasso', 'brush'];

function drawStrokes() {
  const c = $('paint'), g = c.getContext('2d');
  g.clearRect(0, 0, c.width, c.height);
  const view = currentView(1);
  let all = ui.drawing ? ui.strokes.concat([ui.drawing]) : ui.strokes;
  if (ui.sliceLine) all = all.concat([ui.sliceLine]);
  for (const s of all) {
    if (!sameView(s.view, view) || s.frame !== ui.frame) continue;
    g.strokeStyle = colours[s.role];
    g.lineWidth = 3;
    g.beginPath();
    if (s.role === 'roi' || s.role === 'marquee') {
      const [x0, y0, x1, y1] = s.points;
      g.rect(Math.min(x0, x1), Math.min(y0, y1), Math.abs(x1 - x0), Math.abs(y1 - y0));
    } else {
      for (let i = 0; i < s.points.length; i += 2) {
        if (i === 0) g.moveTo(s.points[0], s.points[1]); else g.lineTo(s.points[i], s.points[i + 1]);
      }
    }
    g.stroke();
  }
  if (tool() === 'handles') drawHandles(g);
  const n = (role) => ui.strokes.filter((s) => s.role === role).length;
  $('strokes-info').textContent = `${n('object')} object, ${n('background')} background strokes, ${n('roi')} region marquees`;
}

// --- on-screen transform handles (the Move handles tool): at the selection's centre in
// this frame, arrows along x, y and z and a ring about y; dragging one sets Move by or
// Turn (about the centre), and the edit's result is shown, as the typed values are.
const axisColours = ['#ff5a5a', '#5ad25a', '#5a8cff'];
// Projects a scene point into the page's view: [x, y, depth] in its pixels, or null.
function projector() {
  const v = currentView(1);
  let K = v.K, Rt = v.world_to_camera, s = 1, flipH = 0;
  if (v.camera) {
    const c = captureCamera(v.camera);
    K = c.K; Rt = c.world_to_camera; s = v.width / c.width; flipH = c.bottom_left_origin ? c.height : 0;
  }
  const project = (p) => {
    const x = Rt[0] * p[0] + Rt[1] * p[1] + Rt[2] * p[2] + Rt[3];
    const y = Rt[4] * p[0] + Rt[5] * p[1] + Rt[6] * p[2] + Rt[7];
    const z = Rt[8] * p[0] + Rt[9] * p[1] + Rt[10] * p[2] + Rt[11];
    if (!(z > 1e-6)) return null;
    let u = (K[0] * x + K[1] * y + K[2] * z) / z, w = (K[4] * y + K[5] * z) / z;
    if (flipH) w = flipH - 1 - w;
    return [(u + 0.5) * s - 0.5, (w + 0.5) * s - 0.5, z];
  };
  return { project, fx: K[0] * s, right: [Rt[0], Rt[1], Rt[2]], down: [Rt[4], Rt[5], Rt[6]] };
}

// The handles' geometry in the view: the centre moved by Move by, arrow ends, the ring.
function handleGeometry() {
  if (!ui.handles) return null;
  let t;
  try { t = numbers($('edit-translate').value, 3); } catch (e) { return null; }
  const pr = projector();
  const c = add(ui.handles.centre, t);
  const pc = pr.project(c);
  if (!pc) return null;
  const L = 70 * pc[2] / pr.fx;  // about 70 pixels long at the centre's depth
  const axes = [[1, 0, 0], [0, 1, 0], [0, 0, 1]].map((e) => pr.project(add(c, mul(e, L))));
  const ring = [];
  for (let i = 0; i <= 48; ++i) {  // angle a about +y takes x to (cos a, 0, -sin a)
    const a = i / 48 * 2 * Math.PI;
    ring.push(pr.project(add(c, mul([Math.cos(a), 0, -Math.sin(a)], L * 0.8))));
  }
  return { pr, c, pc, L, axes, ring };
}

function drawHandles(g) {
  const h = handleGeometry();
  if (!h) return;
  g.lineWidth = 2;
  g.strokeStyle = '#ffd24a';
  g.beginPath();
  h.ring.forEach((p, i) => { if (p) (i ? g.lineTo(p[0], p[1]) : g.moveTo(p[0], p[1])); });
  g.stroke();
  h.axes.forEach((p, i) => {
    if (!p) return;
    g.strokeStyle = axisColours[i];
    g.lineWidth = 3;
    g.beginPath(); g.moveTo(h.pc[0], h.pc[1]); g.lineTo(p[0], p[1]); g.stroke();
    g.fillStyle = axisColours[i];
    g.beginPath(); g.arc(p[0], p[1], 5, 0, 2 * Math.PI); g.fill();
  });
  g.fillStyle = '#ffffff';
  g.beginPath(); g.arc(h.pc[0], h.pc[1], 6, 0, 2 * Math.PI); g.fill();
}

// The angle (degrees) of the ring's point nearest the screen point p: the turn that
// brings the ring's 0 there, whatever the ring looks like from this view.
function ringAngle(h, p) {
  let best = 0, bd = Infinity;
  for (let a = 0; a < 360; a += 0.5) {
    const r = a * Math.PI / 180;
    const q = h.pr.project(add(h.c, mul([Math.cos(r), 0, -Math.sin(r)], h.L * 0.8)));
    if (!q) continue;
    const d = Math.hypot(q[0] - p[0], q[1] - p[1]);
    if (d < bd) { bd = d; best = a; }
  }
  return best;
}

function distToSegment(p, a, b) {
  const ab = [b[0] - a[0], b[1] - a[1]], ap = [p[0] - a[0], p[1] - a[1]];
  const t = Math.max(0, Math.min(1, (ap[0] * ab[0] + ap[1] * ab[1]) / Math.max(1e-9, ab[0] * ab[0] + ab[1] * ab[1])));
  return Math.hypot(ap[0] - t * ab[0], ap[1] - t * ab[1]);
}

// Where the selection is: asked of the server when the tool is picked, the frame or the
// selection changes; its centre is also the pivot the turn is about.
async function loadHandles() {
  const sel = $('selection').value;
  ui.handles = null;
  if (!sel || tool() !== 'handles') { drawStrokes(); return; }
  try {
    const out = await apiJson('/api/selection_centre', { selection: sel, frame: ui.frame });
    ui.handles = { centre: out.centre, selection: sel };
    $('edit-pivot').value = out.centre.map((x) => round6(x)).join(', ');
  } catch (e) { $('edit-error').textContent = e.message; }
  drawStrokes();
}

// A press on a handle starts its drag: the handle nearest the press (the centre, an
// arrow, the ring), within a few pixels; null when the press is on none.
function grabHandle(p) {
  const h = handleGeometry();
  if (!h) return null;
  const t0 = numbers($('edit-translate').value, 3), turn0 = Number($('edit-rotate').value) || 0;
  let best = { d: 9 - 3, grab: null };  // the centre: within 9 pixels (its 3-pixel bonus below)
  const offer = (d, grab) => { if (d < best.d) best = { d, grab }; };
  offer(Math.hypot(p[0] - h.pc[0], p[1] - h.pc[1]) - 3, { kind: 'plane', from: p, t0, h });
  for (let i = 0; i < 3; ++i) {
    if (h.axes[i]) offer(distToSegment(p, h.pc, h.axes[i]), { kind: 'axis', axis: i, from: p, t0, h });
  }
  for (let i = 0; i + 1 < h.ring.length; ++i) {
    if (!h.ring[i] || !h.ring[i + 1]) continue;
    offer(distToSegment(p, h.ring[i], h.ring[i + 1]), { kind: 'ring', from: p, turn0, a0: ringAngle(h, p), h });
  }
  return best.grab;
}

function dragHandle(g, p) {
  const h = g.h;
  if (g.kind === 'axis') {
    const e = h.axes[g.axis];
    const d = [e[0] - h.pc[0], e[1] - h.pc[1]], len = Math.hypot(d[0], d[1]);
    if (len < 1) return;
    const along = ((p[0] - g.from[0]) * d[0] + (p[1] - g.from[1]) * d[1]) / (len * len) * h.L;
    const t = g.t0.slice();
    t[g.axis] += along;
    $('edit-translate').value = t.map(round6).join(', ');
  } else if (g.kind === 'plane') {  // across the view at the centre's depth
    const k = h.pc[2] / h.pr.fx;
    const m = add(mul(h.pr.right, (p[0] - g.from[0]) * k), mul(h.pr.down, (p[1] - g.from[1]) * k));
    $('edit-translate').value = add(g.t0, m).map(round6).join(', ');
  } else {  // round the ring: the angle it has turned, followed past 180 degrees
    const a = ringAngle(h, p);
    let da = a - (g.last !== undefined ? g.last : g.a0);
    if (da > 180) da -= 360;
    if (da < -180) da += 360;
    g.turned = (g.turned || 0) + da;
    g.last = a;
    $('edit-rotate').value = Math.round((g.turn0 + g.turned) * 10) / 10;
  }
  drawStrokes();
}

function tool() { return document.querySelector('input[name=tool]:checked').value; }

function pixelOf(ev) {
  const r = $('paint').getBoundingClientRect();
  const v = currentView(1);
  const x = Math.min(v.width - 1, Math.max(0, Math.round((ev.clientX - r.left) * v.width / r.width)));
  const y = Math.min(v.height - 1, Math.max(0, Math.round((ev.clientY - r.top) * v.height / r.height)));
  return [x, y];
}

function onDown(ev) {
  ev.preventDefault();
  $('paint').setPointerCapture(ev.pointerId);
  const t = tool();
  if (t === 'orbit') {
    if (ui.camera !== 'virtual') {  // orbiting leaves the capture camera for the virtual one
      ui.virtual = virtualFrom(ui.camera);
      ui.camera = 'virtual';
      $('camera').value = 'virtual';
    }
    ui.dragging = { x: ev.clientX, y: ev.clientY, pan: ev.shiftKey || ev.button === 2 };
    return;
  }
  const p = pixelOf(ev);
  if (t === 'handles') {
    ui.handleDrag = grabHandle(p);
    if (!ui.handleDrag) say(ui.handles ? 'drag an arrow, the ring or the centre' : 'pick a selection to move first', !ui.handles);
    return;
  }
  if (t === 'slice' && ui.camera === 'virtual') {
    say('draw the slice line on a capture camera\'s view', true);
    return;
  }
  ui.drawing = { role: t, view: currentView(1), frame: ui.frame,
                 points: t === 'roi' || t === 'slice' || t === 'marquee' ? [p[0], p[1], p[0], p[1]] : [p[0], p[1]] };
  drawStrokes();
}

function onMove(ev) {
  if (ui.dragging) {
    const dx = ev.clientX - ui.dragging.x, dy = ev.clientY - ui.dragging.y;
    ui.dragging.x = ev.clientX; ui.dragging.y = ev.clientY;
    const v = ui.virtual;
    const { r, d } = basis(v);
    if (ui.dragging.pan) {
      const s = Math.hypot(...sub(v.eye, v.target)) * 0.002;
      const m = add(mul(r, -dx * s), mul(d, -dy * s));
      v.eye = add(v.eye, m); v.target = add(v.target, m);
    } else {  // orbit about the target: yaw about the world's up, pitch about the view's right
      let o = sub(v.eye, v.target);
      o = rotate(o, [0, 1, 0], -dx * 0.008);
      const o2 = rotate(o, r, -dy * 0.008);
      if (Math.abs(norm(o2)[1]) < 0.98) o = o2;
      v.eye = add(v.target, o);
    }
    render(0.5);
    return;
  }
  if (ui.handleDrag) { dragHandle(ui.handleDrag, pixelOf(ev)); return; }
  if (!ui.drawing) return;
  const p = pixelOf(ev);
  if (['roi', 'slice', 'marquee'].includes(ui.drawing.role)) { ui.drawing.points[2] = p[0]; ui.drawing.points[3] = p[1]; }
  else {
    const n = ui.drawing.points.length;
    if (Math.hypot(p[0] - ui.drawing.points[n - 2], p[1] - ui.drawing.points[n - 1]) >= 2) ui.drawing.points.push(p[0], p[1]);
  }
  drawStrokes();
}

function onUp() {
  if (ui.dragging) { ui.dragging = null; render(1); return; }
  if (ui.handleDrag) { ui.handleDrag = null; edit('transform'); return; }
  if (!ui.drawing) return;
  const s = ui.drawing;
  ui.drawing = null;
  if (s.role === 'slice') { ui.sliceLine = s; drawStrokes(); showSlice(); return; }
  if (selectTools.includes(s.role)) { drawStrokes(); select(s); return; }
  if (s.role === 'roi') {
    const [x0, y0, x1, y1] = s.points;
    s.points = [Math.min(x0, x1), Math.min(y0, y1), Math.max(x0, x1), Math.max(y0, y1)];
    if (s.points[2] - s.points[0] < 2 || s.points[3] - s.points[1] < 2) { drawStrokes(); return; }
  }
  ui.strokes.push(s);
  drawStrokes();
}

function rotate(v, axis, angle) {  // Rodrigues
  const k = norm(axis), c = Math.cos(angle), s = Math.sin(angle);
  return add(add(mul(v, c), mul(cross(k, v), s)), mul(k, dot(k, v) * (1 - c)));
}

function onWheel(ev) {
  ev.preventDefault();
  if (ui.camera !== 'virtual') { ui.virtual = virtualFrom(ui.camera); ui.camera = 'virtual'; $('camera').value = 'virtual'; }
  const v = ui.virtual;
  const o = sub(v.eye, v.target);
  v.eye = add(v.target, mul(o, Math.pow(1.1, Math.sign(ev.deltaY))));
  render(0.5);
  clearTimeout(ui.wheelTimer);
  ui.wheelTimer = setTimeout(() => render(1), 200);
}

// The basic tools (Sect. 4.1, ops.select): a marquee, lasso or brush drawn on a view and
// applied at once. On a capture camera's view the points go in that camera's own pixels;
// on a virtual view, in the view's, and the view becomes a render step of the job that
// the select step names (view), as strokes do.
async function select(s) {
  const c = s.view.camera ? captureCamera(s.view.camera) : null;
  const k = c ? c.width / s.view.width : 1;
  const px = s.points.map((v) => round6(v * k));
  const name = $('sel-name').value.trim(), mode = $('sel-mode').value;
  const frames = [Number($('sel-first').value), Number($('sel-last').value)];
  const options = c ? { name, mode, tool: s.role, camera: c.name } : { name, mode, tool: s.role, view: s.view, frame: s.frame };
  if (s.role === 'marquee') {
    options.rect = [Math.min(px[0], px[2]), Math.min(px[1], px[3]), Math.max(px[0], px[2]), Math.max(px[1], px[3])];
    options.frames = frames;
  } else if (s.role === 'lasso') {
    if (px.length < 6) { $('sel-error').textContent = 'a lasso needs at least 3 points'; return; }
    options.polygon = px;
    options.frames = frames;
  } else {
    options.stroke = px;
    options.frame = s.frame;
    options.radius = Number($('sel-radius').value);
  }
  const where = c ? c.name : `a virtual view at frame ${s.frame}`;
  const comment = `${s.role} (${mode}) '${name}' drawn on ${where}${s.role === 'brush' ? (c ? ' at frame ' + s.frame : '') : ', frames ' + frames.join('-')} (hv serve).`;
  if (await applySteps([{ op: 'ops.select', options, comment }], 'select', 'sel-error')) {
    $('selection').value = name;
    if ($('mode').value === 'plain') $('mode').value = 'selection';
    render(1);
  }
}

// The oblique space-time slice of the line (Sect. 3.2): the line in the capture camera's
// own pixels, rendered through a camera that frames the slice.
async function showSlice() {
  const s = ui.sliceLine;
  if (!s) return;
  const c = captureCamera(s.view.camera);
  const k = c.width / s.view.width;
  const [x0, y0, x1, y1] = s.points.map((v) => round6(v * k));
  if (Math.hypot(x1 - x0, y1 - y0) < 2) return;
  const sel = $('selection').value;
  let mode = $('mode').value;
  if ((mode === 'selection' || mode === 'mask') && !sel) mode = 'plain';
  // Time as space: the sequence's length as deep as half the scene is wide.
  const st = ui.state, b = st.bounds;
  const seconds = (st.frames[1] - st.frames[0] + 1) / st.fps;
  const timeScale = round6(0.5 * Math.max(b[3] - b[0], b[5] - b[2], 1e-3) / seconds);
  const body = { slice: { camera: c.name, from: [x0, y0], to: [x1, y1], time_scale: timeScale }, width: currentView(1).width, height: Math.round(currentView(1).height / 2), mode };
  if (mode === 'selection' || mode === 'mask') body.selection = sel;
  busy('space-time slice');
  try {
    const blob = await (await api('/api/slice_view', body)).blob();
    $('slice-view').src = URL.createObjectURL(blob);
    $('slice-panel').hidden = false;
    $('slice-caption').textContent = `The space-time slice of the line from (${x0}, ${y0}) to (${x1}, ${y1}) in ${c.name}: ` +
        `along the line across, time into the picture at ${timeScale} scene units a second (ops.slice kind = "line").`;
  } catch (e) { say('slice: ' + e.message, true); } finally { idle(); }
}

// --- actions: each is a job step, applied by the server's job runner
async function applySteps(steps, what, errorBox) {
  $(errorBox).textContent = '';
  busy(what);
  try {
    const out = await apiJson('/api/apply', { steps });
    setState(out.state);
    say(`${what}: done in ${out.seconds.toFixed(2)} s (store version ${out.version})`);
    return out;
  } catch (e) {
    $(errorBox).textContent = e.message;
    say(what + ' failed: the store is unchanged', true);
    return null;
  } finally {
    idle();
  }
}

function strokesOf(role) {
  return ui.strokes.filter((s) => s.role === role).map((s) => ({ view: s.view, frame: s.frame, points: s.points }));
}

async function cut() {
  const name = $('cut-name').value.trim();
  const first = Number($('cut-first').value), last = Number($('cut-last').value);
  const options = {
    name, mode: 'replace', frames: [first, last], radius: Number($('cut-radius').value),
    object_strokes: strokesOf('object'), background_strokes: strokesOf('background'),
  };
  if ($('cut-grid').checked) options.grid_arcs = true;
  const roi = strokesOf('roi');
  if (roi.length) options.roi_marquees = roi;
  const n = (r) => ui.strokes.filter((s) => s.role === r).length;
  const comment = `Graph cut '${name}' (hv serve): ${n('object')} object and ${n('background')} background strokes, ` +
      `${n('roi')} region marquees, frames ${first}-${last}.`;
  const out = await applySteps([{ op: 'ops.select.graphcut', options, comment }], 'cut', 'cut-error');
  if (out) {
    const d = (out.steps[0] || {}).details || {};
    say(`cut: done in ${out.seconds.toFixed(2)} s, ${d.selected} of ${d.roi_nodes} samples selected` +
        (d.graph_kept ? ' (the graph of the cut before, refined)' : '') + ` (store version ${out.version})`);
    $('selection').value = name;
    $('mode').value = 'selection';
    render(1);
  }
}

function numbers(text, n) {
  const v = text.split(/[ ,]+/).filter((x) => x !== '').map(Number);
  if (v.length !== n || v.some((x) => !Number.isFinite(x))) throw new Error(`give ${n} numbers`);
  return v;
}

async function edit(kind) {
  const sel = $('selection').value;
  if (!sel && kind !== 'paste') { $('edit-error').textContent = 'cut or select something first'; return; }
  let step;
  try {
    const translate = numbers($('edit-translate').value, 3), pivot = numbers($('edit-pivot').value, 3);
    const turn = Number($('edit-rotate').value), shift = Number($('edit-shift').value), scale = Number($('edit-scale').value);
    const clipboard = $('edit-clipboard').value.trim(), from = $('edit-from').value.trim();
    if (kind === 'copy') {  // nothing to see: applied at once
      await applySteps([{ op: 'edit.copy', options: { selection: sel, clipboard }, comment: `Copy '${sel}' into clipboard '${clipboard}' (hv serve).` }], 'copy', 'edit-error');
      return;
    }
    if (kind === 'delete') step = { op: 'edit.delete', options: { selection: sel }, comment: `Delete '${sel}' (hv serve).` };
    else if (kind === 'cut') step = { op: 'edit.cut', options: { selection: sel, clipboard }, comment: `Cut '${sel}' into clipboard '${clipboard}' (hv serve).` };
    else if (kind === 'paste') {
      const source = from ? { from } : { clipboard };
      step = { op: 'edit.paste', options: { ...source, select_as: 'pasted', translate, rotate: [0, turn, 0], pivot, time_shift: shift, time_scale: scale },
               comment: `Paste ${from ? 'the store ' + from : "clipboard '" + clipboard + "'"} as 'pasted', moved by ${translate.join(', ')}, turned ${turn} deg about ${pivot.join(', ')}, shifted ${shift} frames (hv serve).` };
    }
    else if (kind === 'clone') {
      step = { op: 'edit.clone', options: { selection: sel, select_as: sel + '-clone', translate, rotate: [0, turn, 0], pivot, time_shift: shift },
               comment: `Clone '${sel}' moved by ${translate.join(', ')}, turned ${turn} deg about ${pivot.join(', ')} (hv serve).` };
    } else {
      step = { op: 'edit.transform', options: { selection: sel, translate, rotate: [0, turn, 0], pivot, time_shift: shift, time_scale: scale },
               comment: `Move '${sel}' by ${translate.join(', ')}, turn ${turn} deg about ${pivot.join(', ')}, shift ${shift} frames, slow ${scale}x (hv serve).` };
    }
  } catch (e) { $('edit-error').textContent = e.message; return; }
  // Shown first: the page renders the edit's result (scrub and orbit to look), then Apply
  // commits it or Discard drops it.
  ui.pendingEdit = step;
  $('edit-what').textContent = `preview of ${step.op}`;
  $('edit-confirm').hidden = false;
  const what = step.op === 'edit.paste' ? (step.options.from || `clipboard '${step.options.clipboard}'`) : `'${sel}'`;
  say(`Preview of ${step.op} ${what}: Apply commits it, Discard drops it (scrub and orbit to look)`);
  render(1);
}

async function editApply() {
  const step = ui.pendingEdit;
  ui.pendingEdit = null;
  $('edit-confirm').hidden = true;
  if (step && await applySteps([step], step.op, 'edit-error')) {
    if (step.op === 'edit.transform') {  // the selection is where it was moved: the handles start again there
      $('edit-translate').value = '0, 0, 0';
      $('edit-rotate').value = '0';
      loadHandles();
    }
    render(1);
  }
}

function editDiscard() {
  ui.pendingEdit = null;
  $('edit-confirm').hidden = true;
  say('the edit was discarded; the store is unchanged');
  render(1);
}

async function history(which) {
  busy(which);
  try {
    const out = await apiJson('/api/' + which, {});
    setState(out.state);
    say(`${which}: store version ${out.version} reads as version ${out.reads_as}`);
    render(1);
  } catch (e) { say(which + ': ' + e.message, true); } finally { idle(); }
}

async function save() {
  try {
    const out = await apiJson('/api/save', {});
    say(`saved ${out.saved} (replay: hv run ${out.saved} --set store=COPY)`);
  } catch (e) { say('save: ' + e.message, true); }
}

// --- the render panel: a render.splat step through the current view, or a camera path
// through the keyframes set while scrubbing
const keys = [];
function addKey() {
  if (ui.camera !== 'virtual') { ui.virtual = virtualFrom(ui.camera); ui.camera = 'virtual'; $('camera').value = 'virtual'; }
  const v = ui.virtual;
  const k = { frame: ui.frame, position: v.eye.map(round6), look_at: v.target.map(round6) };
  const at = keys.findIndex((x) => x.frame === ui.frame);
  if (at >= 0) keys[at] = k; else keys.push(k);
  keys.sort((a, b) => a.frame - b.frame);
  showKeys();
}
function showKeys() {
  $('render-keys').textContent = keys.length ? `camera path: keyframes at frames ${keys.map((k) => k.frame).join(', ')}` : 'camera: the current view';
}

async function renderRun() {
  const view = currentView(1);
  const options = { output: $('render-output').value.trim(), png: $('render-png').checked, exr: $('render-exr').checked,
                    video: $('render-video').checked, width: view.width, height: view.height };
  if (keys.length) Object.assign(options, { camera: 'path', keyframes: keys, fov: round6(ui.virtual.fov) });
  else if (view.camera) options.camera = view.camera;
  else Object.assign(options, { camera: 'matrix', K: view.K, world_to_camera: view.world_to_camera });
  const sel = $('render-selection').value.trim();
  if (sel) options.selection = sel;
  const comment = keys.length ? `Render along a camera path of ${keys.length} keyframes (hv serve).` : 'Render the view shown in hv serve.';
  $('render-error').textContent = '';
  busy('rendering');
  try {
    const out = await apiJson('/api/render', { step: { op: 'render.splat', options, comment } });
    setState(out.state);
    say(`render: ${out.outputs.length} files in ${out.seconds.toFixed(1)} s, e.g. ${out.outputs[0] || ''}`);
  } catch (e) {
    $('render-error').textContent = e.message;
    say('render failed', true);
  } finally { idle(); }
}

// --- any store-writing step, its form made from the operator registry (hv ops --json)
let registry = [];
function opForm() {
  const op = registry.find((o) => o.name === $('op-name').value);
  const form = $('op-form');
  form.innerHTML = '';
  if (!op) return;
  $('op-help').textContent = op.help;
  for (const o of op.options) {
    if (o.type === 'strokes' || o.type === 'keyframes') continue;  // painted with the tools above
    const label = document.createElement('label');
    const name = document.createElement('span');
    name.textContent = o.name + (o.required ? ' *' : '');
    name.title = o.help;
    let input;
    if (o.choices) {
      input = document.createElement('select');
      for (const c of o.choices) input.append(new Option(c === '' ? '(none)' : c, c));
      input.value = o.default;
    } else if (o.type === 'bool') {
      input = document.createElement('input');
      input.type = 'checkbox';
      input.checked = o.default === 'true';
    } else {
      input = document.createElement('input');
      input.placeholder = o.default;
    }
    input.dataset.option = o.name;
    input.dataset.type = o.type;
    input.title = o.help;
    label.append(name, input);
    form.append(label);
  }
}
function opValue(input) {
  const t = input.dataset.type;
  if (t === 'bool') return input.checked;
  const text = input.value.trim();
  if (t === 'int' || t === 'number') {
    const v = Number(text);
    if (!Number.isFinite(v)) throw new Error(`${input.dataset.option}: not a number`);
    return v;
  }
  if (t === 'array') return JSON.parse(text.startsWith('[') ? text : `[${text}]`);
  return text;
}
async function opApply() {
  const op = $('op-name').value;
  const options = {};
  try {
    for (const input of $('op-form').querySelectorAll('[data-option]')) {
      const o = registry.find((x) => x.name === op).options.find((x) => x.name === input.dataset.option);
      if (input.dataset.type === 'bool' ? input.checked === (o.default === 'true') :
          (input.tagName === 'SELECT' ? input.value === o.default : input.value.trim() === '')) continue;
      options[input.dataset.option] = opValue(input);
    }
  } catch (e) { $('op-error').textContent = e.message; return; }
  if (await applySteps([{ op, options, comment: `${op} from the page's step form (hv serve).` }], op, 'op-error')) render(1);
}

// --- state
async function setState(s) {
  ui.state = s;
  $('store-name').textContent = s.store + '  (version ' + s.version + ')';
  const fr = $('frame');
  fr.min = s.frames[0]; fr.max = s.frames[1];
  if (ui.frame < s.frames[0] || ui.frame > s.frames[1]) ui.frame = s.frames[0];
  fr.value = ui.frame;
  $('frame-label').textContent = `frame ${ui.frame} (${s.frames[0]}-${s.frames[1]})`;
  const sel = $('selection'), keep = sel.value;
  sel.innerHTML = '';
  sel.append(new Option('(none)', ''));
  for (const x of s.selections) sel.append(new Option(`${x.name} (${x.samples})`, x.name));
  sel.value = s.selections.some((x) => x.name === keep) ? keep : '';
  $('undo').disabled = !s.can_undo;
  $('redo').disabled = !s.can_redo;
  const h = $('history');
  h.innerHTML = '';
  for (const v of s.history) {
    const li = document.createElement('li');
    const what = v.note && v.note.op ? v.note.op : v.kind;
    li.textContent = `v${v.version} ${what}`;
    h.append(li);
  }
  h.scrollTop = h.scrollHeight;
  try { $('job-text').textContent = await (await api('/api/job')).text(); } catch (e) { /* shown elsewhere */ }
}

// scale: 0.5 while the slider moves (a half-size draft, as while the camera moves; the
// full view follows when it rests).
function setFrame(f, scale) {
  const s = ui.state;
  ui.frame = Math.min(s.frames[1], Math.max(s.frames[0], f));
  $('frame').value = ui.frame;
  $('frame-label').textContent = `frame ${ui.frame} (${s.frames[0]}-${s.frames[1]})`;
  clearTimeout(ui.scrubTimer);
  if (scale && scale !== 1) {
    render(scale);
    ui.scrubTimer = setTimeout(() => render(1), 200);
  } else {
    render(1);
  }
  if (tool() === 'handles' && !ui.playing) loadHandles();
}

function play() {
  if (ui.playing) { clearInterval(ui.playing); ui.playing = null; $('play').textContent = '\u25B6'; return; }
  $('play').textContent = '\u275A\u275A';
  ui.playing = setInterval(() => {
    if (ui.rendering) return;
    setFrame(ui.frame >= ui.state.frames[1] ? ui.state.frames[0] : ui.frame + 1);
  }, 40);
}

async function start() {
  const s = await apiJson('/api/state');
  const cam = $('camera');
  for (const c of s.cameras) cam.append(new Option(`${c.name} (capture)`, c.name));
  cam.append(new Option('virtual (orbit)', 'virtual'));
  ui.state = s;
  ui.camera = s.cameras.length ? s.cameras[0].name : 'virtual';
  cam.value = ui.camera;
  ui.virtual = virtualFrom(ui.camera);
  ui.frame = s.frames[0];
  $('cut-first').value = s.frames[0];
  $('cut-last').value = s.frames[0];
  $('sel-first').value = s.frames[0];
  $('sel-last').value = s.frames[1];
  await setState(s);
  const paint = $('paint');
  paint.addEventListener('pointerdown', onDown);
  paint.addEventListener('pointermove', onMove);
  paint.addEventListener('pointerup', onUp);
  paint.addEventListener('contextmenu', (e) => e.preventDefault());
  paint.addEventListener('wheel', onWheel, { passive: false });
  cam.addEventListener('change', () => { ui.camera = cam.value; if (ui.camera === 'virtual' && !ui.virtual) ui.virtual = virtualFrom(''); render(1); });
  for (const id of ['size', 'mode', 'selection']) $(id).addEventListener('change', () => render(1));
  $('selection').addEventListener('change', loadHandles);
  for (const r of document.querySelectorAll('input[name=tool]')) r.addEventListener('change', loadHandles);
  $('edit-centre').addEventListener('click', async () => {
    const sel = $('selection').value;
    if (!sel) { $('edit-error').textContent = 'pick a selection first'; return; }
    try {
      const out = await apiJson('/api/selection_centre', { selection: sel, frame: ui.frame });
      $('edit-pivot').value = out.centre.map((x) => round6(x)).join(', ');
    } catch (e) { $('edit-error').textContent = e.message; }
  });
  $('frame').addEventListener('input', () => setFrame(Number($('frame').value), 0.5));
  $('play').addEventListener('click', play);
  $('cut').addEventListener('click', cut);
  $('clear-strokes').addEventListener('click', () => { ui.strokes = []; drawStrokes(); });
  $('edit-delete').addEventListener('click', () => edit('delete'));
  $('edit-clone').addEventListener('click', () => edit('clone'));
  $('edit-transform').addEventListener('click', () => edit('transform'));
  for (const k of ['copy', 'cut', 'paste']) $('edit-' + k).addEventListener('click', () => edit(k));
  $('edit-apply').addEventListener('click', editApply);
  $('edit-discard').addEventListener('click', editDiscard);
  $('undo').addEventListener('click', () => history('undo'));
  $('redo').addEventListener('click', () => history('redo'));
  $('save').addEventListener('click', save);
  $('cancel').addEventListener('click', cancelRunning);
  $('render-key').addEventListener('click', addKey);
  $('render-clear').addEventListener('click', () => { keys.length = 0; showKeys(); });
  $('render-run').addEventListener('click', renderRun);
  showKeys();
  registry = await apiJson('/api/ops');
  for (const o of registry) if (o.writes_store) $('op-name').append(new Option(o.name, o.name));
  $('op-name').addEventListener('change', opForm);
  opForm();
  $('op-apply').addEventListener('click', opApply);
  document.addEventListener('keydown', (e) => {
    if (e.target.tagName === 'INPUT' && e.target.type !== 'radio' && e.target.type !== 'range') return;
    const pick = (v) => { document.querySelector(`input[name=tool][value=${v}]`).checked = true; };
    if ((e.ctrlKey || e.metaKey) && e.key.toLowerCase() === 'z') { e.preventDefault(); history(e.shiftKey ? 'redo' : 'undo'); }
    else if ((e.ctrlKey || e.metaKey) && e.key.toLowerCase() === 'y') { e.preventDefault(); history('redo'); }
    else if ((e.ctrlKey || e.metaKey) && e.key.toLowerCase() === 's') { e.preventDefault(); save(); }
    else if (e.key === 'Escape') cancelRunning();
    else if (e.key === 'ArrowLeft') setFrame(ui.frame - 1);
    else if (e.key === 'ArrowRight') setFrame(ui.frame + 1);
    else if (e.key === ' ') { e.preventDefault(); play(); }
    else if (e.key === 'o') pick('orbit');
    else if (e.key === 'f') pick('object');
    else if (e.key === 'b') pick('background');
    else if (e.key === 'r') pick('roi');
    else if (e.key === 's') pick('slice');
    else if (e.key === 'm') pick('marquee');
    else if (e.key === 'l') pick('lasso');
    else if (e.key === 'p') pick('brush');
    else if (e.key === 'g') { pick('handles'); loadHandles(); }
    else if (e.key === 'c') cut();
    else if (e.key === 'k') addKey();
  });
  render(1);
  say('Paint object (F), background (B) and a region (R) on any view and frame, then Cut (C). Orbit (O): drag, shift-drag pans, wheel zooms.');
}

start().catch((e) => say('could not load the store: ' + e.message, true));
