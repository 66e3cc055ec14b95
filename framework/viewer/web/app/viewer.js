// The `ccgs view` page. The server hands the field over in chunks (3DGS PLY with SH) in a scattered
// order, so the scene appears at once and fills in: the first, small one is packed on this thread
// (pack_ply.js) and drawn before the others are asked for; Spark's worker parses the rest, two in
// flight. Beside each chunk come its Gaussians' centres, pick radii and labels (`.points`), which
// drive show / hide / isolate, the identity colours and picking. Field coordinates use OpenCV axes
// (y down, z forward); the scene root turns them 180 degrees about x into three.js axes (y up,
// looking down -z).
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import { SparkRenderer, SplatMesh, utils } from '@sparkjsdev/spark';
import { packPly } from './pack_ply.js';

const token = new URLSearchParams(location.search).get('token') || '';
const params = new URLSearchParams(location.search);
const $ = (id) => document.getElementById(id);

const canvas = $('canvas');
const renderer = new THREE.WebGLRenderer({ canvas, antialias: false, preserveDrawingBuffer: true });
renderer.setPixelRatio(1);
renderer.setClearColor(0x000000, 1);
const scene = new THREE.Scene();
const camera = new THREE.PerspectiveCamera(60, 1, 0.01, 1000);
// Spark sorts in a worker and says when a new order (or other update) is ready: draw it then.
const spark = new SparkRenderer({ renderer, onDirty: () => requestRender(2) });
scene.add(spark);
const rendererMs = performance.now();
const root = new THREE.Group();  // OpenCV field axes -> three.js axes
root.quaternion.set(1, 0, 0, 0);
scene.add(root);
const controls = new OrbitControls(camera, canvas);
controls.enableDamping = false;

const state = {
  info: null,           // /api/scene
  chunks: [],           // {mesh, labels: Int32Array, points: Float32Array (x y z radius per Gaussian), base, identity}
  objects: new Map(),   // id -> object of info.objects
  hidden: new Set(),    // ids not shown
  identity: false,
  selected: 0,
  box: null,            // THREE.Box3Helper of the selected object
  loadedGaussians: 0,
  // From page start (performance.now()) to: the renderer made (modules loaded, WebGL context and
  // Spark set up), /api/scene answered, the first chunk fetched (both parts), handed to Spark,
  // parsed by Spark, and the first frame showing splats submitted.
  rendererMs,
  sceneMs: null,
  firstChunkMs: null,
  firstParseStartMs: null,
  firstParsedMs: null,
  firstFrameMs: null,
  loadedMs: null,       // from page start to every chunk shown
  generation: 0,        // bumped when the field is reloaded after an edit
};

// ---- drawing on demand: a change asks for a few frames (Spark sorts in a worker, so the frames
// after a change show the re-sorted splats); nothing is drawn while nothing changes.
let framesWanted = 0, framesDrawn = 0, frameWaiters = [];
const fpsTimes = [];
function requestRender(frames = 8) {
  const idle = framesWanted === 0;
  framesWanted = Math.max(framesWanted, frames);
  if (idle) requestAnimationFrame(draw);
}
function draw() {
  resize();
  renderer.render(scene, camera);
  framesDrawn++;
  const now = performance.now();
  fpsTimes.push(now);
  while (fpsTimes.length > 30) fpsTimes.shift();
  if (fpsTimes.length > 1) $('fps').textContent = `${(1000 * (fpsTimes.length - 1) / (now - fpsTimes[0])).toFixed(1)} fps`;
  if (state.firstFrameMs === null && state.loadedGaussians > 0) state.firstFrameMs = now;
  frameWaiters = frameWaiters.filter((w) => (framesDrawn >= w.until ? (w.resolve(), false) : true));
  framesWanted--;
  if (framesWanted > 0 || frameWaiters.length) requestAnimationFrame(draw);
  else framesWanted = 0;
}
// Resolves after `frames` more frames have been drawn.
function frames(count) {
  return new Promise((resolve) => {
    frameWaiters.push({ until: framesDrawn + count, resolve });
    requestRender(count);
  });
}
// Resolves once Spark has no sort running or pending for three frames in a row: the picture on
// the canvas is then the final one for the current camera and splats.
async function settle(limit = 600) {
  let quiet = 0;
  for (let i = 0; i < limit && quiet < 3; i++) {
    await frames(1);
    quiet = spark.sorting || spark.sortDirty ? 0 : quiet + 1;
  }
  await frames(1);
}
function resize() {
  const w = canvas.clientWidth, h = canvas.clientHeight;
  if (canvas.width !== w || canvas.height !== h) {
    renderer.setSize(w, h, false);
    camera.aspect = w / h;
    camera.updateProjectionMatrix();
  }
}
controls.addEventListener('change', () => requestRender());
window.addEventListener('resize', () => requestRender());

// ---- coordinates
const toThree = (x, y, z) => new THREE.Vector3(x, -y, -z);
function objectColor(id) {
  const o = state.objects.get(id);
  return o ? o.color : [0, 0, 0];
}

// Puts the camera at dataset viewpoint i (OpenCV camera-to-world, row major).
function setViewpoint(i) {
  const c = state.info.cameras[i];
  if (!c) return false;
  const m = c.cam_to_world;
  const flip = new THREE.Matrix4().makeScale(1, -1, -1);
  const pose = new THREE.Matrix4().set(m[0], m[1], m[2], m[3], m[4], m[5], m[6], m[7], m[8], m[9], m[10], m[11], 0, 0, 0, 1);
  const world = new THREE.Matrix4().multiplyMatrices(flip, pose).multiply(flip);
  world.decompose(camera.position, camera.quaternion, new THREE.Vector3());
  camera.fov = (2 * Math.atan(c.height / (2 * c.fy)) * 180) / Math.PI;
  camera.updateProjectionMatrix();
  camera.updateMatrixWorld(true);
  const forward = new THREE.Vector3(0, 0, -1).applyQuaternion(camera.quaternion);
  controls.target.copy(camera.position).addScaledVector(forward, Math.max(0.5, sceneRadius() * 0.5));
  controls.update();
  camera.quaternion.setFromRotationMatrix(new THREE.Matrix4().extractRotation(world));
  $('viewpoints').value = String(i);
  requestRender();
  return true;
}

function sceneBox() {
  const box = new THREE.Box3();
  for (const o of state.info.objects) {
    box.expandByPoint(toThree(...o.bbox.min));
    box.expandByPoint(toThree(...o.bbox.max));
  }
  return box;
}
function sceneRadius() {
  const box = sceneBox();
  return box.isEmpty() ? 1 : box.getSize(new THREE.Vector3()).length() / 2;
}
function overview() {
  const box = sceneBox();
  const center = box.isEmpty() ? new THREE.Vector3() : box.getCenter(new THREE.Vector3());
  const r = sceneRadius();
  camera.fov = 60;
  camera.updateProjectionMatrix();
  camera.position.copy(center).add(new THREE.Vector3(0, r * 0.6, r * 2.2));
  controls.target.copy(center);
  controls.update();
  requestRender();
}

// ---- colours and visibility: each chunk keeps its Gaussians' own first packed word (RGBA8) and
// an identity version of it; the shown word is chosen per Gaussian and the alpha zeroed if hidden.
// The identity view draws every Gaussian of opacity >= 0.1 opaque in its object's colour (and
// leaves fainter ones out), so each pixel shows the object that owns it rather than a blend of
// its colour with the background; the Gaussian falloff still softens the edges.
function prepareChunk(chunk) {
  const packed = chunk.mesh.packedSplats;
  const n = packed.numSplats;
  chunk.base = new Uint32Array(n);
  chunk.identity = new Uint32Array(n);
  const scratch = new Uint32Array(4);
  for (let i = 0; i < n; i++) {
    const word = packed.packedArray[i * 4];
    chunk.base[i] = word;
    const [r, g, b] = objectColor(chunk.labels[i]);
    scratch[0] = word;
    utils.setPackedSplatRgb(scratch, 0, r / 255, g / 255, b / 255, packed.splatEncoding);
    chunk.identity[i] = (scratch[0] & 0x00ffffff) | ((word >>> 24) >= 26 ? 0xff000000 : 0);
  }
}
function applyChunk(chunk) {
  const packed = chunk.mesh.packedSplats;
  const words = packed.packedArray, labels = chunk.labels;
  const source = state.identity ? chunk.identity : chunk.base;
  const hidden = state.hidden;
  for (let i = 0; i < labels.length; i++) {
    words[i * 4] = hidden.has(labels[i]) ? source[i] & 0x00ffffff : source[i];
  }
  packed.setMaxSh(state.identity ? 0 : 3);  // identity colours are flat, without view dependence
  packed.needsUpdate = true;
  chunk.mesh.updateVersion();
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
function pick(px, py) {
  camera.updateMatrixWorld(true);
  const view = camera.matrixWorldInverse, proj = camera.projectionMatrix;
  const w = canvas.clientWidth, h = canvas.clientHeight;
  const focal = h / (2 * Math.tan((camera.fov * Math.PI) / 360));
  const v = new THREE.Vector3();
  let best = 0, bestDepth = Infinity;
  for (const chunk of state.chunks) {
    const p = chunk.points, labels = chunk.labels;
    for (let i = 0; i < labels.length; i++) {
      const radius = p[i * 4 + 3];
      if (radius <= 0 || state.hidden.has(labels[i])) continue;
      v.set(p[i * 4], -p[i * 4 + 1], -p[i * 4 + 2]).applyMatrix4(view);
      const depth = -v.z;
      if (depth <= camera.near || depth >= bestDepth) continue;
      v.applyMatrix4(proj);
      const sx = (v.x * 0.5 + 0.5) * w, sy = (0.5 - v.y * 0.5) * h;
      const reach = Math.max(3, (radius * focal) / depth);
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
function projectBox(id) {
  const o = state.objects.get(id);
  if (!o) return null;
  camera.updateMatrixWorld(true);
  const w = canvas.clientWidth, h = canvas.clientHeight;
  let x0 = Infinity, y0 = Infinity, x1 = -Infinity, y1 = -Infinity;
  for (let k = 0; k < 8; k++) {
    const c = toThree(k & 1 ? o.bbox.max[0] : o.bbox.min[0], k & 2 ? o.bbox.max[1] : o.bbox.min[1],
                      k & 4 ? o.bbox.max[2] : o.bbox.min[2]).project(camera);
    x0 = Math.min(x0, (c.x * 0.5 + 0.5) * w); x1 = Math.max(x1, (c.x * 0.5 + 0.5) * w);
    y0 = Math.min(y0, (0.5 - c.y * 0.5) * h); y1 = Math.max(y1, (0.5 - c.y * 0.5) * h);
  }
  return { x0, y0, x1, y1 };
}

function select(id) {
  state.selected = id;
  if (state.box) { root.remove(state.box); state.box.dispose(); state.box = null; }
  const o = state.objects.get(id);
  $('selection').hidden = !o;
  if (o) {
    const box = new THREE.Box3(new THREE.Vector3(...o.bbox.min), new THREE.Vector3(...o.bbox.max));
    state.box = new THREE.Box3Helper(box, new THREE.Color(1, 1, 0));
    root.add(state.box);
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
  // The first (small) chunk is packed here, at once; the others in Spark's worker (see pack_ply.js).
  const mesh = k === 0 ? new SplatMesh({ packedSplats: packPly(ply) })
                       : new SplatMesh({ fileBytes: new Uint8Array(ply), fileName: `chunk${k}.ply` });
  await mesh.initialized;
  if (generation !== state.generation) { mesh.dispose(); return; }
  if (state.firstParsedMs === null) state.firstParsedMs = performance.now();
  if (mesh.packedSplats.numSplats !== n) throw new Error(`chunk ${k}: ${mesh.packedSplats.numSplats} splats, ${n} labels`);
  const chunk = { mesh, labels, points: xyzr };
  prepareChunk(chunk);
  applyChunk(chunk);
  root.add(mesh);
  state.chunks.push(chunk);
  state.loadedGaussians += n;
  status();
  requestRender();
}

function status(extra = '') {
  const i = state.info;
  $('status').textContent = `${i.field} · ${state.loadedGaussians.toLocaleString()} / ${i.gaussians.toLocaleString()} ` +
    `Gaussians · SH ${i.sh_degree} · ${i.objects.length} objects${extra ? ' · ' + extra : ''}`;
}

async function loadField() {
  const generation = ++state.generation;
  for (const chunk of state.chunks) { root.remove(chunk.mesh); chunk.mesh.dispose(); }
  state.chunks = [];
  state.loadedGaussians = 0;
  // The first load takes what index.html already asked for.
  const early = generation === 1 ? window.ccgsEarly : null;
  state.info = (early && (await early.info)) || (await (await fetchOk('/api/scene')).json());
  if (state.sceneMs === null) state.sceneMs = performance.now();
  state.objects = new Map(state.info.objects.map((o) => [o.id, o]));
  for (const id of [...state.hidden]) if (id !== 0 && !state.objects.has(id)) state.hidden.delete(id);
  status();
  renderObjectList();
  // The first chunk alone, until Spark has sorted and drawn it: the rest would compete with it for
  // the server, the worker and, on a busy machine, the processor. Then two chunks in flight: one
  // parses while the next downloads.
  if (state.info.chunks > 0) {
    await loadChunk(0, generation, early);
    await settle(60);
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
async function edit(request) {
  try {
    const result = await post('/api/edit', request);
    $('edit-note').textContent = result.edits.map((e) => `${e.edit} ${e.id}`).join(', ') + ' (not saved yet)';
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
    const forward = new THREE.Vector3(0, 0, -1).applyQuaternion(camera.quaternion);
    const right = new THREE.Vector3(1, 0, 0).applyQuaternion(camera.quaternion);
    const up = new THREE.Vector3(0, 1, 0).applyQuaternion(camera.quaternion);
    const moves = { w: forward, s: forward.clone().negate(), d: right, a: right.clone().negate(), e: up, q: up.clone().negate() };
    const m = moves[e.key.toLowerCase()];
    if (m) {
      camera.position.addScaledVector(m, step);
      controls.target.addScaledVector(m, step);
      controls.update();
      requestRender();
    }
  });
  // A click that did not drag picks.
  let down = null;
  canvas.addEventListener('pointerdown', (e) => { down = [e.offsetX, e.offsetY]; });
  canvas.addEventListener('pointerup', (e) => {
    if (down && Math.hypot(e.offsetX - down[0], e.offsetY - down[1]) < 4) select(pick(e.offsetX, e.offsetY));
    down = null;
  });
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
  const axis = new THREE.Vector3(0, 1, 0);
  const start = performance.now();
  let n = 0;
  while (performance.now() - start < seconds * 1000) {
    const offset = camera.position.clone().sub(controls.target).applyAxisAngle(axis, 0.01);
    camera.position.copy(controls.target).add(offset);
    camera.lookAt(controls.target);
    await frames(1);
    n++;
  }
  return (n * 1000) / (performance.now() - start);
}

// What the browser tests (and anyone scripting the page) use.
window.ccgsViewer = {
  state, pick, projectBox, objectColor, setHidden, isolate, showAll, setIdentity, setViewpoint, select, frames,
  settle, measureFps, ready: null,
};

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
