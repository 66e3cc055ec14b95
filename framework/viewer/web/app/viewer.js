// The `ccgs view` page, drawn with PlayCanvas's engine (its unified Gaussian splat renderer: every
// chunk's splats are sorted together, in a worker). The server hands the field over in chunks
// (3DGS PLY with SH) in a scattered order, so the scene appears at once and fills in: the first,
// small one is drawn before the others are asked for, then two are in flight. Each chunk is read
// on this thread (read_ply.js) into its own splat resource. Beside each chunk come its Gaussians'
// centres, pick radii and labels (`.points`), which drive show / hide / isolate, the identity
// colours and picking. Field coordinates are the dataset's; the scene root turns the field's up
// axis (/api/scene's `up`, recorded by the run; OpenCV's -y when unknown) into the engine's +Y by
// the same smallest rotation the exporters use (exporters/common/frame.h), so the orbit, the pitch
// limit and the fly keys keep the floor down.
import * as pc from 'playcanvas';
import { readPly } from './read_ply.js';

const token = new URLSearchParams(location.search).get('token') || '';
const params = new URLSearchParams(location.search);
const $ = (id) => document.getElementById(id);

const canvas = $('canvas');
const app = new pc.Application(canvas, {
  graphicsDeviceOptions: { deviceTypes: ['webgl2'], antialias: false, alpha: false, preserveDrawingBuffer: true },
});
app.graphicsDevice.maxPixelRatio = 1;
app.setCanvasFillMode(pc.FILLMODE_NONE);
app.autoRender = false;  // drawn on demand (see requestRender)
const camera = new pc.Entity('camera');
camera.addComponent('camera', { clearColor: new pc.Color(0, 0, 0, 1), fov: 60, nearClip: 0.01, farClip: 1000 });
app.root.addChild(camera);
const root = new pc.Entity('field');  // field axes -> the engine's axes (setUp)
root.setLocalEulerAngles(180, 0, 0);
app.root.addChild(root);
app.start();
const rendererMs = performance.now();

// The identity view draws each splat in the flat colour its resource holds, without the
// view-dependent (SH) terms: the work buffer's colour is replaced by the stored one.
const FLAT_COLOUR = {
  glsl: `
uniform float ccgsFlat;
void modifySplatCenter(inout vec3 center) {}
void modifySplatRotationScale(vec3 originalCenter, vec3 modifiedCenter, inout vec4 rotation, inout vec3 scale) {}
void modifySplatColor(vec3 center, inout vec4 color) { if (ccgsFlat > 0.5) color = getColor(); }
`,
  wgsl: `
uniform ccgsFlat: f32;
fn modifySplatCenter(center: ptr<function, vec3f>) {}
fn modifySplatRotationScale(originalCenter: vec3f, modifiedCenter: vec3f, rotation: ptr<function, vec4f>, scale: ptr<function, vec3f>) {}
fn modifySplatColor(center: vec3f, color: ptr<function, vec4f>) { if (uniform.ccgsFlat > 0.5) { *color = getColor(); } }
`,
};

const state = {
  info: null,           // /api/scene
  chunks: [],           // {entity, resource, labels: Int32Array, points: Float32Array (x y z radius per Gaussian), base, identity}
  objects: new Map(),   // id -> object of info.objects
  hidden: new Set(),    // ids not shown
  identity: false,
  selected: 0,
  loadedGaussians: 0,
  // From page start (performance.now()) to: the renderer made (engine loaded, WebGL context),
  // /api/scene answered, the first chunk fetched (both parts), its reading started and its splat
  // resource made, and the first frame showing splats submitted.
  rendererMs,
  sceneMs: null,
  firstChunkMs: null,
  firstParseStartMs: null,
  firstParsedMs: null,
  firstFrameMs: null,
  loadedMs: null,       // from page start to every chunk shown
  generation: 0,        // bumped when the field is (re)loaded: at start, after an edit, after a lost context
};

// ---- drawing on demand: a change asks for a few frames, and a frame is drawn whenever the
// engine's sort (which runs in a worker) has a new order for it; nothing is drawn while nothing
// changes. The engine says with each frame whether what it drew holds every splat it has been
// given (`frame:ready`).
let framesWanted = 0, framesDrawn = 0, frameWaiters = [], worldReady = true;
const fpsTimes = [];
function requestRender(frames = 2) {
  framesWanted = Math.max(framesWanted, frames);
}
// The unified splat renderer's sort state, from the engine's own objects (the pinned version's
// GSplatManager and its CPU sorter; there is no public event for "sorted for this camera"):
// `needed` when a sort is due (it is sent to the worker while a frame is drawn), `running` while
// the worker sorts, `ready` when a finished order waits to be drawn.
function sortState() {
  const out = { needed: false, running: false, ready: false };
  for (const cameraData of app.renderer.gsplatDirector?.camerasMap?.values() ?? []) {
    for (const layerData of cameraData.layersMap.values()) {
      const manager = layerData.gsplatManager, sorter = manager?.cpuSorter;
      if (!manager) continue;
      out.needed ||= manager.sortNeeded;
      out.running ||= Boolean(sorter && sorter.jobsInFlight > 0);
      out.ready ||= Boolean(sorter && sorter.pendingSorted);
    }
  }
  return out;
}
app.on('update', () => {
  resize();
  const sort = sortState();
  if (framesWanted > 0 || frameWaiters.length || sort.needed || sort.ready) {
    app.renderNextFrame = true;
    framesWanted = Math.max(0, framesWanted - 1);
  }
});
app.systems.gsplat.on('frame:ready', (cam, layer, ready, loading) => { worldReady = ready && !loading; });
app.on('postrender', () => {
  framesDrawn++;
  const now = performance.now();
  fpsTimes.push(now);
  while (fpsTimes.length > 30) fpsTimes.shift();
  if (fpsTimes.length > 1) $('fps').textContent = `${(1000 * (fpsTimes.length - 1) / (now - fpsTimes[0])).toFixed(1)} fps`;
  if (state.firstFrameMs === null && state.loadedGaussians > 0) state.firstFrameMs = now;
  frameWaiters = frameWaiters.filter((w) => (framesDrawn >= w.until ? (w.resolve(), false) : true));
});
app.on('update', drawSelectionBox);
// Resolves after `frames` more frames have been drawn.
function frames(count) {
  return new Promise((resolve) => frameWaiters.push({ until: framesDrawn + count, resolve }));
}
const tick = () => new Promise((resolve) => app.once('frameend', resolve));
// Resolves once nothing is left to draw for three ticks in a row (no frame asked for, no sort
// waiting, every splat in the drawn frame) and one more frame is drawn: the picture on the
// canvas is then the final one for the current camera and splats.
async function settle(limitMs = 30000) {
  const start = performance.now();
  let quiet = 0;
  while (quiet < 3 && performance.now() - start < limitMs) {
    await tick();
    const sort = sortState();
    quiet = framesWanted > 0 || sort.needed || sort.running || sort.ready || !worldReady ? 0 : quiet + 1;
  }
  await frames(1);
}
function resize() {
  const w = canvas.clientWidth, h = canvas.clientHeight;
  if (w > 0 && h > 0 && (canvas.width !== w || canvas.height !== h)) {
    app.setCanvasResolution(pc.RESOLUTION_FIXED, w, h);
    requestRender();
  }
}
window.addEventListener('resize', () => requestRender());

// ---- coordinates: field to the engine's world, R p with R the smallest rotation taking the
// field's up to +Y (for up = -y, the half turn about x)
let R = [1, 0, 0, 0, -1, 0, 0, 0, -1];
function rotationToYUp(u) {
  const n = Math.hypot(u[0], u[1], u[2]) || 1;
  const x = u[0] / n, y = u[1] / n, z = u[2] / n;
  if (y < -1 + 1e-12) return [1, 0, 0, 0, -1, 0, 0, 0, -1];
  const v = [-z, 0, x], c = y;  // up x (0, 1, 0)
  const k = [0, -v[2], v[1], v[2], 0, -v[0], -v[1], v[0], 0];
  const r = [1, 0, 0, 0, 1, 0, 0, 0, 1];
  for (let i = 0; i < 3; i++) {
    for (let j = 0; j < 3; j++) {
      let kk = 0;
      for (let m = 0; m < 3; m++) kk += k[i * 3 + m] * k[m * 3 + j];
      r[i * 3 + j] += k[i * 3 + j] + kk / (1 + c);
    }
  }
  return r;
}
function setUp(up) {
  R = rotationToYUp(up || [0, -1, 0]);
  const m = new pc.Mat4().set([R[0], R[3], R[6], 0, R[1], R[4], R[7], 0, R[2], R[5], R[8], 0, 0, 0, 0, 1]);
  root.setLocalRotation(new pc.Quat().setFromMat4(m));
}
const toWorld = (x, y, z) => new pc.Vec3(R[0] * x + R[1] * y + R[2] * z, R[3] * x + R[4] * y + R[5] * z,
                                         R[6] * x + R[7] * y + R[8] * z);
function objectColor(id) {
  const o = state.objects.get(id);
  return o ? o.color : [0, 0, 0];
}

// ---- navigation: orbit about a target (drag), pan (right-drag), zoom (wheel), fly (W A S D Q E)
const orbit = { target: new pc.Vec3() };
const MAX_PITCH = (85 * Math.PI) / 180;
const WORLD_UP = new pc.Vec3(0, 1, 0);
function cameraMoved() {
  requestRender();
}
function orbitBy(yaw, pitch) {
  const offset = camera.getPosition().clone().sub(orbit.target);
  const r = offset.length();
  let theta = Math.atan2(offset.x, offset.z) - yaw;
  // The pitch stays within 85 degrees of the horizon: the camera never goes over the pole, where
  // the up direction on screen would flip.
  let phi = Math.asin(Math.max(-1, Math.min(1, offset.y / r))) + pitch;
  phi = Math.max(-MAX_PITCH, Math.min(MAX_PITCH, phi));
  camera.setPosition(orbit.target.x + r * Math.cos(phi) * Math.sin(theta), orbit.target.y + r * Math.sin(phi),
                     orbit.target.z + r * Math.cos(phi) * Math.cos(theta));
  camera.lookAt(orbit.target, WORLD_UP);
  cameraMoved();
}
function moveBy(delta) {
  camera.setPosition(camera.getPosition().clone().add(delta));
  orbit.target.add(delta);
  cameraMoved();
}
function zoomBy(factor) {
  const offset = camera.getPosition().clone().sub(orbit.target).mulScalar(factor);
  camera.setPosition(orbit.target.clone().add(offset));
  cameraMoved();
}
function wireNavigation() {
  let drag = null;
  canvas.addEventListener('contextmenu', (e) => e.preventDefault());
  canvas.addEventListener('pointerdown', (e) => {
    drag = { x: e.offsetX, y: e.offsetY, button: e.button, startX: e.offsetX, startY: e.offsetY };
    canvas.setPointerCapture(e.pointerId);
  });
  canvas.addEventListener('pointermove', (e) => {
    if (!drag) return;
    const dx = e.offsetX - drag.x, dy = e.offsetY - drag.y;
    drag.x = e.offsetX; drag.y = e.offsetY;
    if (!dx && !dy) return;
    if (drag.button === 0) orbitBy((dx * 2 * Math.PI) / canvas.clientHeight, (dy * Math.PI) / canvas.clientHeight);
    else {
      const distance = camera.getPosition().distance(orbit.target);
      const perPixel = (2 * distance * Math.tan((camera.camera.fov * Math.PI) / 360)) / canvas.clientHeight;
      moveBy(camera.right.clone().mulScalar(-dx * perPixel).add(camera.up.clone().mulScalar(dy * perPixel)));
    }
  });
  canvas.addEventListener('pointerup', (e) => {
    // A click that did not drag picks.
    if (drag && drag.button === 0 && Math.hypot(e.offsetX - drag.startX, e.offsetY - drag.startY) < 4) select(pick(e.offsetX, e.offsetY));
    drag = null;
  });
  canvas.addEventListener('wheel', (e) => { e.preventDefault(); zoomBy(Math.exp(e.deltaY * 0.001)); }, { passive: false });
}

// Puts the camera at dataset viewpoint i (OpenCV camera-to-world, row major): R M F, the field's
// frame turned into the engine's (R) and the OpenCV camera's axes into the engine camera's
// (F = diag(1, -1, -1)).
function setViewpoint(i) {
  const c = state.info.cameras[i];
  if (!c) return false;
  const m = c.cam_to_world, f = [1, -1, -1];
  const r = (row, col) => {
    let v = 0;
    for (let k = 0; k < 3; k++) v += R[row * 3 + k] * m[k * 4 + col];
    return v * f[col];
  };
  const t = toWorld(m[3], m[7], m[11]);
  const pose = new pc.Mat4().set([r(0, 0), r(1, 0), r(2, 0), 0, r(0, 1), r(1, 1), r(2, 1), 0, r(0, 2), r(1, 2), r(2, 2), 0,
    t.x, t.y, t.z, 1]);
  camera.setPosition(pose.getTranslation());
  camera.setRotation(new pc.Quat().setFromMat4(pose));
  camera.camera.fov = (2 * Math.atan(c.height / (2 * c.fy)) * 180) / Math.PI;
  orbit.target.copy(camera.getPosition()).add(camera.forward.clone().mulScalar(Math.max(0.5, sceneRadius() * 0.5)));
  $('viewpoints').value = String(i);
  cameraMoved();
  return true;
}

function sceneBox() {
  let min = null, max = null;
  for (const o of state.info.objects) {
    for (const p of [toWorld(...o.bbox.min), toWorld(...o.bbox.max)]) {
      min = min ? new pc.Vec3(Math.min(min.x, p.x), Math.min(min.y, p.y), Math.min(min.z, p.z)) : p.clone();
      max = max ? new pc.Vec3(Math.max(max.x, p.x), Math.max(max.y, p.y), Math.max(max.z, p.z)) : p.clone();
    }
  }
  return min ? { min, max } : null;
}
function sceneRadius() {
  const box = sceneBox();
  return box ? box.max.distance(box.min) / 2 : 1;
}
// "Reset view": the whole scene from above its side, looking at its centre, floor down.
function overview() {
  const box = sceneBox();
  const center = box ? box.min.clone().add(box.max).mulScalar(0.5) : new pc.Vec3();
  const r = sceneRadius();
  camera.camera.fov = 60;
  camera.setPosition(center.x, center.y + r * 0.6, center.z + r * 2.2);
  camera.lookAt(center, WORLD_UP);
  orbit.target.copy(center);
  cameraMoved();
}
// "Look at selected": the target moves to the selected object's box centre and the camera, keeping
// its direction (levelled), backs off until the box fills about half the view.
function lookAtSelected() {
  const o = state.objects.get(state.selected);
  if (!o) return false;
  const a = toWorld(...o.bbox.min), b = toWorld(...o.bbox.max);
  const center = a.clone().add(b).mulScalar(0.5);
  const radius = Math.max(0.05, a.distance(b) / 2);
  const distance = radius / Math.tan((camera.camera.fov * Math.PI) / 360) * 1.6;
  const back = camera.getPosition().clone().sub(orbit.target);
  if (back.length() < 1e-9) back.set(0, 0, 1);
  back.normalize();
  const pitch = Math.max(-MAX_PITCH, Math.min(MAX_PITCH, Math.asin(Math.max(-1, Math.min(1, back.y)))));
  const yaw = Math.atan2(back.x, back.z);
  orbit.target.copy(center);
  camera.setPosition(center.x + distance * Math.cos(pitch) * Math.sin(yaw), center.y + distance * Math.sin(pitch),
                     center.z + distance * Math.cos(pitch) * Math.cos(yaw));
  camera.lookAt(center, WORLD_UP);
  cameraMoved();
  return true;
}

// ---- colours and visibility: each chunk keeps its Gaussians' own colour and opacity (RGBA as
// half floats, what the engine's colour texture holds) and an identity version of them; the shown
// one is chosen per Gaussian, its opacity zeroed if hidden, and written to the texture. The
// identity view draws every Gaussian of opacity >= 0.1 opaque in its object's colour (and leaves
// fainter ones out), so each pixel shows the object that owns it rather than a blend of its
// colour with the background; the Gaussian falloff still softens the edges.
const HALF_ONE = pc.FloatPacking.float2Half(1);
const EMPTY_COLUMN = new Float32Array(0);
function prepareChunk(chunk) {
  const texture = chunk.resource.streams.getTexture('splatColor');
  const n = chunk.labels.length;
  chunk.base = texture.lock().slice(0, n * 4);
  texture.unlock();
  chunk.identity = new Uint16Array(n * 4);
  const opaqueFrom = pc.FloatPacking.float2Half(0.1);  // half floats of positive values order as integers
  const halves = new Map();  // object id -> its colour as half floats, converted once per object
  for (let i = 0; i < n; i++) {
    const id = chunk.labels[i];
    let colour = halves.get(id);
    if (!colour) halves.set(id, (colour = objectColor(id).map((c) => pc.FloatPacking.float2Half(c / 255))));
    chunk.identity.set(colour, i * 4);
    chunk.identity[i * 4 + 3] = chunk.base[i * 4 + 3] >= opaqueFrom && chunk.base[i * 4 + 3] < 0x8000 ? HALF_ONE : 0;
  }
}
function applyChunk(chunk) {
  const texture = chunk.resource.streams.getTexture('splatColor');
  const data = texture.lock();
  const source = state.identity ? chunk.identity : chunk.base, labels = chunk.labels, hidden = state.hidden;
  data.set(source);
  if (hidden.size) for (let i = 0; i < labels.length; i++) if (hidden.has(labels[i])) data[i * 4 + 3] = 0;
  texture.unlock();
  chunk.entity.gsplat.setParameter('ccgsFlat', state.identity ? 1 : 0);  // also redraws its splats
}
function applyAll() {
  for (const chunk of state.chunks) applyChunk(chunk);
  renderObjectList();
  requestRender();
}
function setHidden(id, hidden) {
  if (hidden) state.hidden.add(id); else state.hidden.delete(id);
  applyAll();
}
function isolate(id) {
  state.hidden = new Set([...state.objects.keys(), 0].filter((k) => k !== id));
  applyAll();
}
function showAll() {
  state.hidden.clear();
  applyAll();
}
function setIdentity(on) {
  state.identity = on;
  $('toggle-identity').classList.toggle('on', on);
  applyAll();
}

// ---- picking: the nearest visible Gaussian whose centre lies within its pick radius (or 3
// pixels) of the cursor's ray, by depth along the view. Deterministic: it reads only the served
// centres, radii and labels and the camera.
function viewOf() {
  const view = new pc.Mat4().copy(camera.getWorldTransform()).invert().data;
  const h = canvas.clientHeight;
  return { view, w: canvas.clientWidth, h, focal: h / (2 * Math.tan((camera.camera.fov * Math.PI) / 360)) };
}
// A world point to canvas pixels and depth along the view (x y depth), null behind the camera.
function projectPoint(v, p) {
  const m = v.view;
  const x = m[0] * p.x + m[4] * p.y + m[8] * p.z + m[12];
  const y = m[1] * p.x + m[5] * p.y + m[9] * p.z + m[13];
  const depth = -(m[2] * p.x + m[6] * p.y + m[10] * p.z + m[14]);
  return { x: v.w / 2 + (v.focal * x) / depth, y: v.h / 2 - (v.focal * y) / depth, depth };
}
function pick(px, py) {
  const v = viewOf(), m = v.view, near = camera.camera.nearClip;
  let best = 0, bestDepth = Infinity;
  for (const chunk of state.chunks) {
    const p = chunk.points, labels = chunk.labels;
    for (let i = 0; i < labels.length; i++) {
      const radius = p[i * 4 + 3];
      if (radius <= 0 || state.hidden.has(labels[i])) continue;
      const fx = p[i * 4], fy = p[i * 4 + 1], fz = p[i * 4 + 2];
      const wx = R[0] * fx + R[1] * fy + R[2] * fz, wy = R[3] * fx + R[4] * fy + R[5] * fz, wz = R[6] * fx + R[7] * fy + R[8] * fz;
      const depth = -(m[2] * wx + m[6] * wy + m[10] * wz + m[14]);
      if (depth <= near || depth >= bestDepth) continue;
      const sx = v.w / 2 + (v.focal * (m[0] * wx + m[4] * wy + m[8] * wz + m[12])) / depth;
      const sy = v.h / 2 - (v.focal * (m[1] * wx + m[5] * wy + m[9] * wz + m[13])) / depth;
      const reach = Math.max(3, (radius * v.focal) / depth);
      const dx = sx - px, dy = sy - py;
      if (dx * dx + dy * dy <= reach * reach) {
        best = labels[i];
        bestDepth = depth;
      }
    }
  }
  return best;
}

// The object's bounding box (of its centres) projected to canvas pixels.
// Corner k (0..7; bit b set: the box's maximum along axis b) of an object's box, in world axes.
function boxCorner(o, k) {
  const b = o.bbox;
  return toWorld(k & 1 ? b.max[0] : b.min[0], k & 2 ? b.max[1] : b.min[1], k & 4 ? b.max[2] : b.min[2]);
}

function projectBox(id) {
  const o = state.objects.get(id);
  if (!o) return null;
  const v = viewOf();
  let x0 = Infinity, y0 = Infinity, x1 = -Infinity, y1 = -Infinity;
  for (let k = 0; k < 8; k++) {
    const c = projectPoint(v, boxCorner(o, k));
    x0 = Math.min(x0, c.x); x1 = Math.max(x1, c.x);
    y0 = Math.min(y0, c.y); y1 = Math.max(y1, c.y);
  }
  return { x0, y0, x1, y1 };
}

// The selected object's box, as lines drawn with each frame.
const BOX_COLOUR = new pc.Color(1, 1, 0);
function drawSelectionBox() {
  const o = state.objects.get(state.selected);
  if (!o || !app.renderNextFrame) return;
  const lines = [];
  for (let k = 0; k < 8; k++) for (const bit of [1, 2, 4]) if (!(k & bit)) lines.push(boxCorner(o, k), boxCorner(o, k | bit));
  app.drawLines(lines, BOX_COLOUR);
}

function select(id) {
  state.selected = id;
  const o = state.objects.get(id);
  $('selection').hidden = !o;
  if (o) {
    $('selected-name').textContent = `${o.name} (id ${o.id})`;
    const f = (a) => a.map((x) => x.toFixed(2)).join(', ');
    $('selected-box').textContent = `${o.gaussians} Gaussians · box [${f(o.bbox.min)}] – [${f(o.bbox.max)}]`;
    $('downloads').replaceChildren(...links(o.files));
  }
  renderObjectList();
  const row = document.querySelector(`#objects tr[data-id="${id}"]`);
  if (row) row.scrollIntoView({ block: 'nearest' });
  requestRender();
}

function links(files) {
  return (files || []).map((f) => {
    const a = document.createElement('a');
    a.href = '/files/' + f.path.split('/').map(encodeURIComponent).join('/');
    a.download = f.path.split('/').pop();
    a.textContent = f.format;
    a.title = f.path;
    return a;
  });
}

function renderObjectList() {
  const body = $('objects').tBodies[0];
  body.replaceChildren(...state.info.objects.map((o) => {
    const tr = document.createElement('tr');
    tr.dataset.id = o.id;
    const f = (a) => a.map((x) => x.toFixed(2)).join(', ');
    tr.title = `box [${f(o.bbox.min)}] – [${f(o.bbox.max)}]${o.class ? ' · ' + o.class : ''}`;
    if (o.id === state.selected) tr.className = 'selected';
    const shown = !state.hidden.has(o.id);
    tr.innerHTML = `<td><span class="swatch" style="background: rgb(${o.color.join(',')})"></span></td>
      <td>${o.id}</td><td></td><td>${o.gaussians}</td>
      <td><input type="checkbox" ${shown ? 'checked' : ''} title="show / hide"></td>
      <td><button title="show only this object">isolate</button></td>`;
    tr.children[2].textContent = o.name;
    tr.querySelector('input').addEventListener('click', (e) => { e.stopPropagation(); setHidden(o.id, !e.target.checked); });
    tr.querySelector('button').addEventListener('click', (e) => { e.stopPropagation(); isolate(o.id); });
    tr.addEventListener('click', () => select(o.id));
    return tr;
  }));
}

// ---- loading
async function fetchOk(url, options) {
  const response = await fetch(url, options);
  if (!response.ok) {
    let message = `${response.status} ${response.statusText}`;
    try { message = (await response.json()).error || message; } catch (e) { /* not JSON */ }
    throw new Error(`${url}: ${message}`);
  }
  return response;
}

async function loadChunk(k, generation, early = null) {
  let [ply, points] = [null, null];
  if (early) {
    const parts = await Promise.all([early.ply, early.points]);
    // What index.html fetched before the scene was known is used only if it is of this version.
    if (parts.every((p) => p && p.version === state.info.version)) [ply, points] = parts.map((p) => p.data);
  }
  if (!ply || !points) {
    [ply, points] = await Promise.all([
      fetchOk(`/api/chunk/${k}.ply?v=${state.info.version}`).then((r) => r.arrayBuffer()),
      fetchOk(`/api/chunk/${k}.points?v=${state.info.version}`).then((r) => r.arrayBuffer()),
    ]);
  }
  if (state.firstChunkMs === null) state.firstChunkMs = performance.now();
  const n = points.byteLength / 20;
  const labels = new Int32Array(n), xyzr = new Float32Array(n * 4);
  const view = new DataView(points);
  for (let i = 0; i < n; i++) {
    for (let j = 0; j < 4; j++) xyzr[i * 4 + j] = view.getFloat32(i * 20 + j * 4, true);
    labels[i] = view.getInt32(i * 20 + 16, true);
  }
  if (state.firstParseStartMs === null) state.firstParseStartMs = performance.now();
  const data = readPly(ply);
  if (data.numSplats !== n) throw new Error(`chunk ${k}: ${data.numSplats} splats, ${n} labels`);
  if (generation !== state.generation) return;
  const resource = new pc.GSplatResource(app.graphicsDevice, data);
  // The resource holds the Gaussians in its textures (and their centres, for the sort) from here
  // on; the columns read from the PLY are dropped (a 1M field's are about 250 MB). The engine still
  // asks which properties there are (their names give the SH degree), so the names stay.
  for (const property of data.getElement('vertex').properties) property.storage = EMPTY_COLUMN;
  // Nor does the page keep the textures' own copies once they are on the GPU, but the colours',
  // which it rewrites (show / hide, identity view).
  for (const [name, texture] of resource.streams.textures) if (name !== 'splatColor') texture.setReleaseSourceAfterUpload();
  if (state.firstParsedMs === null) state.firstParsedMs = performance.now();
  const entity = new pc.Entity(`chunk ${k}`);
  entity.addComponent('gsplat', { resource });
  entity.gsplat.setWorkBufferModifier(FLAT_COLOUR);
  const chunk = { entity, resource, labels, points: xyzr };
  prepareChunk(chunk);
  applyChunk(chunk);
  root.addChild(entity);
  state.chunks.push(chunk);
  state.loadedGaussians += n;
  status();
  showLoadedChunks(k === 0);
}

// Each frame that shows new chunks makes the engine lay every splat out and sort them again, so
// while the field loads a frame is drawn for new chunks at most every LOAD_FRAME_GAP_MS (chunks
// that arrive in between are shown together); the first chunk and the last are drawn at once.
const LOAD_FRAME_GAP_MS = 1000;
let lastLoadFrameMs = -Infinity, loadFrameTimer = null;
function showLoadedChunks(now) {
  const due = lastLoadFrameMs + LOAD_FRAME_GAP_MS - performance.now();
  if (now || due <= 0 || state.loadedGaussians === state.info.gaussians) {
    clearTimeout(loadFrameTimer);
    loadFrameTimer = null;
    lastLoadFrameMs = performance.now();
    requestRender();
  } else if (loadFrameTimer === null) {
    loadFrameTimer = setTimeout(() => { loadFrameTimer = null; showLoadedChunks(true); }, due);
  }
}

function status(extra = '') {
  const i = state.info;
  $('status').textContent = `${i.field} · ${state.loadedGaussians.toLocaleString()} / ${i.gaussians.toLocaleString()} ` +
    `Gaussians · SH ${i.sh_degree} · ${i.objects.length} objects${extra ? ' · ' + extra : ''}`;
}

async function loadField() {
  const generation = ++state.generation;
  for (const chunk of state.chunks) { chunk.entity.destroy(); chunk.resource.destroy(); }
  state.chunks = [];
  state.loadedGaussians = 0;
  // The first load takes what index.html already asked for.
  const early = generation === 1 ? window.ccgsEarly : null;
  state.info = (early && (await early.info)) || (await (await fetchOk('/api/scene')).json());
  if (state.sceneMs === null) state.sceneMs = performance.now();
  state.objects = new Map(state.info.objects.map((o) => [o.id, o]));
  setUp(state.info.up && state.info.up.vector);
  // The colour behind the field (`ccgs view --background`): the one it was trained over.
  const background = state.info.background || [0, 0, 0];
  camera.camera.clearColor = new pc.Color(background[0], background[1], background[2], 1);
  for (const id of [...state.hidden]) if (id !== 0 && !state.objects.has(id)) state.hidden.delete(id);
  status();
  renderObjectList();
  // The first chunk alone, until it is sorted and drawn: the rest would compete with it for the
  // server, the sort worker and, on a busy machine, the processor. Then two chunks in flight: one
  // is read while the next downloads.
  if (state.info.chunks > 0) {
    await loadChunk(0, generation, early);
    await settle(10000);
  }
  let next = 1;
  const worker = async () => {
    while (next < state.info.chunks && generation === state.generation) {
      const k = next++;
      await loadChunk(k, generation);
    }
  };
  await Promise.all([worker(), worker()]);
  if (generation === state.generation) {
    state.loadedMs = performance.now();
    status();
  }
}

// ---- edits: the server applies them through the scene graph and writes files; the page only asks.
async function post(url, body) {
  const response = await fetchOk(url, {
    method: 'POST', headers: { 'Content-Type': 'application/json', 'X-Ccgs-Token': token }, body: JSON.stringify(body || {}),
  });
  return response.json();
}
function describeEdit(e) {
  if (e.edit === 'clean') return `clean: ${e.moved} Gaussians moved`;
  if (e.edit === 'split') return `split ${e.id} into ${[e.id, ...e.new.map((p) => p.id)].join(', ')}`;
  if (e.edit === 'merge') return `merged ${e.merged} into ${e.id}`;
  if (e.edit === 'rename') return `renamed ${e.id} to ${e.name}`;
  return `${e.edit} ${e.id}`;
}
async function edit(request) {
  try {
    const result = await post('/api/edit', request);
    $('edit-note').textContent = result.edits.map(describeEdit).join(', ') + ' (not saved yet)';
    await loadField();
    select(state.objects.has(state.selected) ? state.selected : 0);
  } catch (e) {
    $('edit-note').textContent = e.message;
  }
}

function wireControls() {
  $('toggle-identity').addEventListener('click', () => setIdentity(!state.identity));
  $('show-all').addEventListener('click', showAll);
  $('remove').addEventListener('click', () => edit({ remove: [state.selected] }));
  $('reset-view').addEventListener('click', overview);
  $('look-at').addEventListener('click', lookAtSelected);
  $('rename').addEventListener('click', () => edit({ rename: [{ id: state.selected, name: $('new-name').value }] }));
  $('merge').addEventListener('click', () => edit({ merge: [{ id: Number($('merge-into').value), merged: state.selected }] }));
  $('split').addEventListener('click', () => edit({ split: [state.selected] }));
  $('clean').addEventListener('click', () => edit({ clean: true }));
  $('move').addEventListener('click', () => edit({ move: [{ id: state.selected, offset: ['dx', 'dy', 'dz'].map((k) => Number($(k).value)) }] }));
  $('save').addEventListener('click', async () => {
    try { $('edit-note').textContent = 'saved to ' + (await post('/api/save')).saved; } catch (e) { $('edit-note').textContent = e.message; }
  });
  if (!token) {
    for (const b of document.querySelectorAll('.edit button')) b.disabled = true;
    $('edit-note').textContent = 'Edits need the token: open the URL `ccgs view` printed.';
  }
  $('viewpoints').addEventListener('change', (e) => setViewpoint(Number(e.target.value)));
  window.addEventListener('keydown', (e) => {
    if (e.target.tagName === 'INPUT') return;
    if (e.key === 'i' || e.key === 'I') setIdentity(!state.identity);
    const step = sceneRadius() * 0.05;
    // W S along the view, A D level sideways, E Q along the world's up.
    const right = camera.right.clone();
    right.y = 0;
    if (right.length() > 1e-6) right.normalize();
    const moves = { w: camera.forward, s: camera.forward.clone().mulScalar(-1), d: right,
      a: right.clone().mulScalar(-1), e: WORLD_UP, q: WORLD_UP.clone().mulScalar(-1) };
    const m = moves[e.key.toLowerCase()];
    if (m) moveBy(m.clone().mulScalar(step));
    if (e.key === 'r' || e.key === 'R') overview();
    if (e.key === 'f' || e.key === 'F') lookAtSelected();
  });
  wireNavigation();
}

function fillViewpoints() {
  $('viewpoints').replaceChildren(...state.info.cameras.map((c, i) => {
    const option = document.createElement('option');
    option.value = String(i);
    option.textContent = `${i}: ${c.name}`;
    return option;
  }));
  $('scene-files').replaceChildren(...links(state.info.scene_files));
}

// ---- training progress (progress.jsonl): the total loss over iterations, polled while the run goes
async function showProgress() {
  const events = (await (await fetchOk('/api/progress')).json()).filter((e) => e.step === 'optimise');
  if (!events.length) return;
  $('training').hidden = false;
  const last = events[events.length - 1];
  const running = last.done < last.total;
  $('training-state').textContent = running ? `running: ${last.done} / ${last.total}` : `${last.total} iterations`;
  $('training-figures').textContent = Object.entries(last.figures)
    .map(([k, v]) => `${k} ${Number(v).toPrecision(4)}`).join(' · ');
  const svg = $('loss-plot'), w = svg.width.baseVal.value, h = svg.height.baseVal.value;
  const xs = events.map((e) => e.done), ys = events.map((e) => Math.log10(Math.max(e.figures.loss, 1e-12)));
  const x0 = Math.min(...xs), x1 = Math.max(...xs, x0 + 1), y0 = Math.min(...ys), y1 = Math.max(...ys, y0 + 1e-6);
  const points = events.map((e, i) => `${(4 + (w - 8) * (xs[i] - x0) / (x1 - x0)).toFixed(1)},` +
    `${(h - 4 - (h - 8) * (ys[i] - y0) / (y1 - y0)).toFixed(1)}`).join(' ');
  svg.innerHTML = `<rect x="0.5" y="0.5" width="${w - 1}" height="${h - 1}" fill="none" stroke="#444"/>` +
    `<polyline fill="none" stroke="#7ab0e8" stroke-width="1.5" points="${points}"/>` +
    `<text x="6" y="12" fill="#888" font-size="10">loss (log) ${Number(last.figures.loss).toPrecision(3)}</text>`;
  if (running) setTimeout(showProgress, 5000);
}

// Frames per second while the camera orbits the target (a full redraw and re-sort every frame).
async function measureFps(seconds = 5) {
  const start = performance.now();
  let n = 0;
  while (performance.now() - start < seconds * 1000) {
    orbitBy(0.01, 0);
    await frames(1);
    n++;
  }
  return (n * 1000) / (performance.now() - start);
}

// Which way a direction points on screen at the orbit target: the canvas-pixel direction from
// the target's projection to that of a point a little above it (y grows downwards), unit length.
// `fieldUp` (field coordinates) names the direction to follow; default the field's recorded up.
function screenUp(fieldUp) {
  const v = viewOf();
  const d = Math.max(1e-3, camera.getPosition().distance(orbit.target) * 0.05);
  const dir = fieldUp ? toWorld(...fieldUp).normalize() : WORLD_UP.clone();
  const a = projectPoint(v, orbit.target), b = projectPoint(v, orbit.target.clone().add(dir.mulScalar(d)));
  const n = Math.hypot(b.x - a.x, b.y - a.y) || 1;
  return [(b.x - a.x) / n, (b.y - a.y) / n];
}

// What the browser tests (and anyone scripting the page) use.
// The camera (engine world axes) and the orbit target.
function cameraPose() {
  const v = (p) => [p.x, p.y, p.z];
  return { position: v(camera.getPosition()), forward: v(camera.forward), target: v(orbit.target), fov: camera.camera.fov };
}

window.ccgsViewer = {
  state, pick, projectBox, objectColor, setHidden, isolate, showAll, setIdentity, setViewpoint, select, frames,
  settle, measureFps, cameraPose, overview, lookAtSelected, screenUp, ready: null,
};

// The page keeps no copy of most splat textures (see loadChunk): if the browser loses the WebGL
// context, the field is fetched and drawn again once the context is back.
app.graphicsDevice.on('devicerestored', () => {
  loadField().catch((e) => { $('status').textContent = 'error: ' + e.message; });
});

async function main() {
  wireControls();
  const loading = loadField();
  // The scene description arrives before the chunks: place the camera first.
  while (!state.info) await new Promise((r) => setTimeout(r, 5));
  fillViewpoints();
  const view = params.get('view');
  if (!(state.info.cameras.length && setViewpoint(view === null ? 0 : Number(view)))) overview();
  showProgress().catch((e) => console.warn('progress: ' + e.message));
  await loading;
  await frames(2);
}
window.ccgsViewer.ready = main().catch((e) => {
  $('status').textContent = 'error: ' + e.message;
  console.error(e);
  throw e;
});
