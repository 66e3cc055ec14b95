// `ccgs view` in a real browser: Debian's chromium, headless, driven by puppeteer-core, rendering
// WebGL2 on its software renderer (SwiftShader). On a small generated result it checks that the
// page reads the chunks as served, that the canvas shows the field and matches ccgs's own render
// of the same camera, that hiding an object changes the pixels inside its projected box and not
// far outside, that the field comes back after a lost WebGL context, that a click picks the
// object the run's own masks put under that pixel, that the identity view paints that pixel in
// that object's colour, that drag / wheel / W navigate and a viewpoint restores the dataset pose,
// that the server refuses paths outside the result folder and changes
// without the token, that edits go through the server, that a taken port is a clear error, and
// that report.html renders with every image and no console error. Screenshots go to --shots.
//
//   node tests/browser/viewer_browser_test.mjs --tool build/bin/ccgs --work /tmp/w --shots build/browser
//       [--modules .deps/viewer/node_modules] [--chromium /usr/bin/chromium]
import { spawn, spawnSync } from 'node:child_process';
import fs from 'node:fs';
import http from 'node:http';
import { createRequire } from 'node:module';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const here = path.dirname(fileURLToPath(import.meta.url));
const args = Object.fromEntries(process.argv.slice(2).reduce((pairs, a, i, all) =>
  (a.startsWith('--') ? [...pairs, [a.slice(2), all[i + 1]]] : pairs), []));
const tool = path.resolve(args.tool);
const work = path.resolve(args.work);
const shots = path.resolve(args.shots);
const modules = path.resolve(args.modules || path.join(here, '../../.deps/viewer/node_modules'));
const chromium = args.chromium || '/usr/bin/chromium';
const puppeteer = createRequire(path.join(modules, 'noop.js'))('puppeteer-core');

// The viewer's picture against ccgs's own render of the same camera (see the check). A wrong axis,
// camera, colour or SH convention gives far less than this.
const FIDELITY_PSNR_DB = 28;

let failures = 0;
function check(condition, what, detail = '') {
  console.log(`${condition ? 'ok  ' : 'FAIL'} ${what}${detail ? ' — ' + detail : ''}`);
  if (!condition) failures++;
}
function run(argv, options = {}) {
  const t0 = Date.now();
  const r = spawnSync(tool, argv, { encoding: 'utf8', cwd: work, ...options });
  if (r.status !== 0) throw new Error(`ccgs ${argv.join(' ')} failed (${r.status}):\n${r.stderr}`);
  console.log(`     ccgs ${argv[0]}: ${((Date.now() - t0) / 1000).toFixed(1)} s`);
  return r;
}

// ---- a small generated result: 8 frames of the room at 160x120, a short CPU run
fs.rmSync(work, { recursive: true, force: true });
fs.mkdirSync(work, { recursive: true });
fs.mkdirSync(shots, { recursive: true });
run(['generate', '--out', 'scene', '--frames', '8', '--size', '160x120', '--gt-density', '600', '--quiet']);
fs.writeFileSync(path.join(work, 'scene.yaml'), [
  'dataset: {path: scene}',
  'output: result',
  `segmenter: {plugin: org.ccgs.segmenter.noisy_gt, options: {gt_dir: ${path.join(work, 'scene')}}}`,
  'pointmap: {plugin: org.ccgs.pointmap.depth}',
  'associator: {plugin: org.ccgs.associator.pointmap}',
  'optimizer: {plugin: org.ccgs.optimizer.ccgs, options: {iterations: 60, max_initial_gaussians: 15000, device: cpu}}',
  'export: {formats: [glb, ply], per_object: true}',
  '',
].join('\n'));
run(['run', 'scene.yaml', '--quiet']);
const result = path.join(work, 'result');

// ---- the server
function startViewer(extra = []) {
  const child = spawn(tool, ['view', result, '--port', '0', ...extra], { cwd: work });
  let out = '', err = '';
  child.stdout.on('data', (d) => { out += d; });
  child.stderr.on('data', (d) => { err += d; });
  const url = new Promise((resolve, reject) => {
    const timer = setInterval(() => {
      const m = out.match(/(http:\/\/127\.0\.0\.1:(\d+)\/\?token=([0-9a-f]+))/);
      if (m) { clearInterval(timer); resolve({ url: m[1], port: Number(m[2]), token: m[3] }); }
    }, 20);
    child.on('exit', (code) => { clearInterval(timer); reject(new Error(`ccgs view exited ${code}: ${err}`)); });
  });
  return { child, url, stderr: () => err };
}
const viewer = startViewer();
// However the script ends (a failed step throws), the server does not outlive it.
process.on('exit', () => { if (viewer.child.exitCode === null) viewer.child.kill('SIGKILL'); });
const { url, port, token } = await viewer.url;
const base = `http://127.0.0.1:${port}`;

// A raw request, so the path reaches the server exactly as written (no client-side normalising).
function rawGet(rawPath, headers = {}) {
  return new Promise((resolve, reject) => {
    const req = http.request({ host: '127.0.0.1', port, path: rawPath, method: 'GET', headers }, (res) => {
      let body = '';
      res.on('data', (d) => { body += d; });
      res.on('end', () => resolve({ status: res.statusCode, body }));
    });
    req.on('error', reject);
    req.end();
  });
}

const browser = await puppeteer.launch({
  executablePath: chromium,
  headless: true,
  args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--ignore-gpu-blocklist',
         '--disable-dev-shm-usage'],
});
const consoleErrors = [];
const page = await browser.newPage();
page.on('console', (m) => { if (m.type() === 'error') consoleErrors.push(m.text()); });
page.on('pageerror', (e) => consoleErrors.push(e.message));
// The canvas gets 640x480 beside the 300-pixel panel: the dataset cameras' 160x120 scaled by 4.
await page.setViewport({ width: 940, height: 480 });
const t0 = Date.now();
await page.goto(url + '&view=0');
await page.evaluate(() => window.ccgsViewer.ready);
const info = await page.evaluate(() => window.ccgsViewer.state.info);
console.log(`     page loaded ${info.gaussians} Gaussians, ${info.objects.length} objects in ${((Date.now() - t0) / 1000).toFixed(1)} s`);
check(info.cameras.length === 8, 'the dataset poses are the viewpoints', `${info.cameras.length}`);
// The page reads each chunk's PLY itself (app/read_ply.js): the first chunk's Gaussians must come
// out as the server's pick data has them (same count, the same centres to the bit) with the SH
// degree the field has, and the splat resources the page made must hold every Gaussian served.
const reading = await page.evaluate(async () => {
  const { readPly } = await import('/app/read_ply.js');
  const [ply, points] = await Promise.all(['/api/chunk/0.ply', '/api/chunk/0.points'].map(async (u) => (await fetch(u)).arrayBuffer()));
  const data = readPly(ply);
  const n = points.byteLength / 20, view = new DataView(points);
  const [x, y, z] = ['x', 'y', 'z'].map((k) => data.getProp(k));
  let differing = 0;
  for (let i = 0; i < n; i++) {
    if (x[i] !== view.getFloat32(i * 20, true) || y[i] !== view.getFloat32(i * 20 + 4, true) || z[i] !== view.getFloat32(i * 20 + 8, true)) differing++;
  }
  const s = window.ccgsViewer.state;
  return { splats: data.numSplats, n, differing, bands: data.shBands, resources: s.chunks.reduce((t, c) => t + c.resource.numSplats, 0),
           served: s.info.gaussians, degree: s.info.sh_degree };
});
check(reading.splats === reading.n && reading.n > 0 && reading.differing === 0 && reading.bands === reading.degree &&
      reading.resources === reading.served, 'the page reads the chunks as served (count, centres, SH degree) and draws every Gaussian',
      JSON.stringify(reading));
await page.waitForFunction(() => !document.getElementById('training').hidden, { timeout: 10000 }).catch(() => {});
const training = await page.evaluate(() => [document.getElementById('training').hidden, document.getElementById('training-state').textContent,
  document.querySelectorAll('#loss-plot polyline').length]);
check(!training[0] && training[1] === '60 iterations' && training[2] === 1, 'the panel plots the run\'s loss from progress.jsonl',
      `"${training[1]}"`);

// Canvas pixels as RGBA (the WebGL canvas keeps its drawing buffer).
async function grab() {
  const b64 = await page.evaluate(() => {
    const c = document.getElementById('canvas');
    const copy = document.createElement('canvas');
    copy.width = c.width; copy.height = c.height;
    const g = copy.getContext('2d');
    g.drawImage(c, 0, 0);
    const d = g.getImageData(0, 0, c.width, c.height).data;
    let s = '';
    for (let i = 0; i < d.length; i += 8192) s += String.fromCharCode(...d.subarray(i, i + 8192));
    return [c.width, c.height, btoa(s)];
  });
  return { w: b64[0], h: b64[1], px: Buffer.from(b64[2], 'base64') };
}
async function settle() { await page.evaluate(() => window.ccgsViewer.settle()); }
async function shot(name) { await page.screenshot({ path: path.join(shots, name) }); }

// ---- the canvas shows the field
await settle();
const rgb = await grab();
check(rgb.w === 640 && rgb.h === 480, 'the canvas is 640x480', `${rgb.w}x${rgb.h}`);
let lit = 0, sum = 0, sum2 = 0;
for (let i = 0; i < rgb.px.length; i += 4) {
  const l = (rgb.px[i] + rgb.px[i + 1] + rgb.px[i + 2]) / 3;
  if (l > 8) lit++;
  sum += l; sum2 += l * l;
}
const pixels = rgb.w * rgb.h, mean = sum / pixels, sd = Math.sqrt(sum2 / pixels - mean * mean);
check(lit / pixels > 0.3 && sd > 10, 'the canvas is not blank',
      `${(100 * lit / pixels).toFixed(1)}% pixels differ from the background, luminance sd ${sd.toFixed(1)}`);
await shot('viewer_rgb.png');

// ---- the page draws the field as ccgs renders it: the canvas at viewpoint 0 becomes the one
// picture of a COLMAP dataset with that camera (scaled to the canvas, principal point at its
// centre, as the page draws), and `ccgs eval field` scores ccgs's own render of the field against it.
const canvasPng = await page.evaluate(() => document.getElementById('canvas').toDataURL('image/png').split(',')[1]);
const camera0 = info.cameras[0];
const fidelityDir = path.join(work, 'viewer_picture');
fs.mkdirSync(path.join(fidelityDir, 'sparse/0'), { recursive: true });
fs.mkdirSync(path.join(fidelityDir, 'images'), { recursive: true });
fs.writeFileSync(path.join(fidelityDir, 'images/view0.png'), Buffer.from(canvasPng, 'base64'));
const scale = rgb.h / camera0.height;
fs.writeFileSync(path.join(fidelityDir, 'sparse/0/cameras.txt'),
  `1 PINHOLE ${rgb.w} ${rgb.h} ${camera0.fy * scale} ${camera0.fy * scale} ${rgb.w / 2} ${rgb.h / 2}\n`);
{
  // World-to-camera: R^T and -R^T c of the camera-to-world pose; R^T as a unit quaternion (w x y z).
  const m = camera0.cam_to_world;
  const R = [0, 1, 2].map((i) => [0, 1, 2].map((j) => m[j * 4 + i]));  // R^T
  const c = [m[3], m[7], m[11]];
  const t = R.map((row) => -(row[0] * c[0] + row[1] * c[1] + row[2] * c[2]));
  const trace = R[0][0] + R[1][1] + R[2][2];
  let q;
  if (trace > 0) {
    const k = 2 * Math.sqrt(1 + trace);
    q = [k / 4, (R[2][1] - R[1][2]) / k, (R[0][2] - R[2][0]) / k, (R[1][0] - R[0][1]) / k];
  } else {
    const i = R[0][0] >= R[1][1] && R[0][0] >= R[2][2] ? 0 : R[1][1] >= R[2][2] ? 1 : 2, j = (i + 1) % 3, l = (i + 2) % 3;
    const k = 2 * Math.sqrt(1 + R[i][i] - R[j][j] - R[l][l]);
    q = [(R[l][j] - R[j][l]) / k, 0, 0, 0];
    q[1 + i] = k / 4; q[1 + j] = (R[j][i] + R[i][j]) / k; q[1 + l] = (R[l][i] + R[i][l]) / k;
  }
  fs.writeFileSync(path.join(fidelityDir, 'sparse/0/images.txt'), `1 ${q.join(' ')} ${t.join(' ')} 1 view0.png\n\n`);
}
const scores = JSON.parse(run(['--quiet', 'eval', 'field', 'result/field.ply', '--dataset', fidelityDir, '--test-every', '0', '--json']).stdout);
check(scores.psnr >= FIDELITY_PSNR_DB, `the canvas matches ccgs's own render of the field at viewpoint 0 (PSNR ≥ ${FIDELITY_PSNR_DB} dB)`,
      `PSNR ${scores.psnr.toFixed(2)} dB, SSIM ${scores.ssim.toFixed(3)}`);

// ---- hiding an object changes the pixels inside its projected box and not far outside
const boxes = await page.evaluate(() => window.ccgsViewer.state.info.objects.map((o) =>
  ({ id: o.id, n: o.gaussians, box: window.ccgsViewer.projectBox(o.id) })));
const candidates = boxes.filter((b) => b.box.x0 > 20 && b.box.y0 > 20 && b.box.x1 < 620 && b.box.y1 < 460 &&
  (b.box.x1 - b.box.x0) * (b.box.y1 - b.box.y0) > 1500).sort((a, b) => b.n - a.n);
check(candidates.length > 0, 'an object lies wholly in view', `${candidates.length} of ${boxes.length}`);
const target = candidates[0];
await page.evaluate((id) => window.ccgsViewer.setHidden(id, true), target.id);
await settle();
const hidden = await grab();
await shot('viewer_hidden.png');
const margin = 24;
let inChanged = 0, inTotal = 0, outChanged = 0, outTotal = 0;
for (let y = 0; y < rgb.h; y++) {
  for (let x = 0; x < rgb.w; x++) {
    const i = (y * rgb.w + x) * 4;
    const changed = Math.abs(rgb.px[i] - hidden.px[i]) + Math.abs(rgb.px[i + 1] - hidden.px[i + 1]) +
                    Math.abs(rgb.px[i + 2] - hidden.px[i + 2]) > 24;
    const b = target.box;
    if (x >= b.x0 && x <= b.x1 && y >= b.y0 && y <= b.y1) { inTotal++; inChanged += changed; }
    else if (x < b.x0 - margin || x > b.x1 + margin || y < b.y0 - margin || y > b.y1 + margin) { outTotal++; outChanged += changed; }
  }
}
check(inChanged / inTotal > 0.1, `hiding object ${target.id} changes pixels inside its projected box`,
      `${(100 * inChanged / inTotal).toFixed(1)}% of ${inTotal}`);
check(outChanged / outTotal < 0.005, `…and not more than ${margin} px outside it`,
      `${(100 * outChanged / outTotal).toFixed(2)}% of ${outTotal}`);
await page.evaluate(() => window.ccgsViewer.showAll());
await settle();
const shownAgain = await grab();
let restored = 0;
for (let i = 0; i < rgb.px.length; i += 4) restored += Math.abs(rgb.px[i] - shownAgain.px[i]) < 8;
check(restored / pixels > 0.99, 'show all brings the same picture back', `${(100 * restored / pixels).toFixed(2)}% equal`);

// ---- a lost WebGL context: the page keeps no copy of most splat textures, so once the context is
// back it fetches and draws the field again; the picture must be the same.
await page.evaluate(async () => {
  const ext = document.getElementById('canvas').getContext('webgl2').getExtension('WEBGL_lose_context');
  const restored = new Promise((resolve) => document.getElementById('canvas').addEventListener('webglcontextrestored', resolve, { once: true }));
  ext.loseContext();
  await new Promise((resolve) => setTimeout(resolve, 200));
  ext.restoreContext();
  await restored;
});
await page.waitForFunction(() => window.ccgsViewer.state.loadedGaussians === window.ccgsViewer.state.info.gaussians &&
  window.ccgsViewer.state.generation === 2, { timeout: 60000 });
await settle();
const afterLoss = await grab();
let same = 0;
for (let i = 0; i < rgb.px.length; i += 4) same += Math.abs(rgb.px[i] - afterLoss.px[i]) < 8;
check(same / pixels > 0.99, 'after a lost and restored WebGL context the page draws the same picture', `${(100 * same / pixels).toFixed(2)}% equal`);

// ---- a click picks the object the run's mask of frame 0 has under that pixel
const expected = await page.evaluate(async (maskUrl) => {
  const img = new Image();
  img.src = maskUrl;
  await img.decode();
  const c = document.createElement('canvas');
  c.width = img.width; c.height = img.height;
  const g = c.getContext('2d');
  g.drawImage(img, 0, 0);
  const d = g.getImageData(0, 0, img.width, img.height).data;
  const byColor = new Map(window.ccgsViewer.state.info.objects.map((o) => [o.color.join(','), o.id]));
  const at = (x, y) => byColor.get([d[(y * img.width + x) * 4], d[(y * img.width + x) * 4 + 1], d[(y * img.width + x) * 4 + 2]].join(','));
  // Pixels deep inside one object's mask (a 9x9 neighbourhood of one id), per object.
  const inner = new Map();
  for (let y = 4; y < img.height - 4; y++) {
    for (let x = 4; x < img.width - 4; x++) {
      const id = at(x, y);
      if (!id) continue;
      let same = true;
      for (let dy = -4; dy <= 4 && same; dy++) for (let dx = -4; dx <= 4 && same; dx++) same = at(x + dx, y + dy) === id;
      if (same) (inner.get(id) || inner.set(id, []).get(id)).push([x, y]);
    }
  }
  // The object with the most such pixels, and its inner pixel nearest the middle of them.
  const [id, list] = [...inner.entries()].sort((a, b) => b[1].length - a[1].length)[0];
  const mx = list.reduce((s, p) => s + p[0], 0) / list.length, my = list.reduce((s, p) => s + p[1], 0) / list.length;
  const [x, y] = list.reduce((best, p) => (Math.hypot(p[0] - mx, p[1] - my) < Math.hypot(best[0] - mx, best[1] - my) ? p : best));
  return { id, x, y, w: img.width, scale: 640 / img.width };
}, `${base}/files/masks/preview/${info.cameras[0].name}.png`);
const clickX = Math.round((expected.x + 0.5) * expected.scale), clickY = Math.round((expected.y + 0.5) * expected.scale);
await page.mouse.click(300 + clickX, clickY);
await settle();
const picked = await page.evaluate(() => window.ccgsViewer.state.selected);
check(picked === expected.id, `a click at (${clickX}, ${clickY}) picks object ${expected.id}`, `picked ${picked}`);
const row = await page.evaluate(() => document.querySelector('#objects tr.selected')?.dataset.id);
check(Number(row) === expected.id, 'its row is highlighted', `row ${row}`);
await shot('viewer_picked.png');

// ---- the identity view paints that pixel in the object's colour
await page.keyboard.press('i');
await settle();
const identity = await grab();
await shot('viewer_identity.png');
await page.screenshot({ path: path.join(shots, 'viewer_identity.jpg'), type: 'jpeg', quality: 80 });
const ids = await page.evaluate(() => [...document.querySelectorAll('#objects tr[data-id]')].map((r) => Number(r.dataset.id)));
const colours = await page.evaluate((list) => list.map((id) => window.ccgsViewer.objectColor(id)), ids);
const colour = colours[ids.indexOf(expected.id)];
const i = (clickY * identity.w + clickX) * 4;
const got = [identity.px[i], identity.px[i + 1], identity.px[i + 2]];
// Where the opaque splats leave a little of the black background between them, the pixel is the
// object's colour scaled by their coverage: fit that scale for every object's colour and require
// the clicked object's to fit (coverage at least 0.8) and to fit best.
const fit = (c) => {
  const k = (got[0] * c[0] + got[1] * c[1] + got[2] * c[2]) / Math.max(1, c[0] * c[0] + c[1] * c[1] + c[2] * c[2]);
  return { k, off: Math.max(...got.map((v, j) => Math.abs(v - k * c[j]))) };
};
const mine = fit(colour);
const best = ids.map((id, n) => ({ id, ...fit(colours[n]) })).sort((a, b) => a.off - b.off)[0];
check(mine.off <= 12 && mine.k >= 0.8 && mine.k <= 1.05 && best.id === expected.id,
      `the identity view's colour at the click is object ${expected.id}'s`,
      `rgb(${got}) vs rgb(${colour}): coverage ${mine.k.toFixed(2)}, off ${mine.off.toFixed(1)}, best fit object ${best.id}`);
await page.keyboard.press('i');

// ---- navigation: a drag orbits about the target (the distance to it stays), the wheel zooms
// (towards the target), W flies forward (camera and target together), and the viewpoint list
// puts the camera back on the dataset's pose
{
  const pose = () => page.evaluate(() => window.ccgsViewer.cameraPose());
  const sub = (a, b) => a.map((x, k) => x - b[k]);
  const norm = (a) => Math.hypot(...a);
  const start = await pose();
  const distance = norm(sub(start.position, start.target));
  await page.mouse.move(300 + 320, 240);
  await page.mouse.down();
  await page.mouse.move(300 + 360, 250, { steps: 4 });
  await page.mouse.up();
  const orbited = await pose();
  check(norm(sub(orbited.position, start.position)) > 0.05 * distance &&
        Math.abs(norm(sub(orbited.position, orbited.target)) - distance) < 1e-3 * distance,
        'a drag orbits the camera about its target', `moved ${norm(sub(orbited.position, start.position)).toFixed(3)}, distance ${distance.toFixed(3)}`);
  await page.mouse.wheel({ deltaY: 200 });
  const zoomed = await pose();
  const ratio = norm(sub(zoomed.position, zoomed.target)) / distance;
  check(Math.abs(ratio - Math.exp(0.2)) < 1e-3, 'the wheel zooms out by e^(deltaY/1000)', `distance ×${ratio.toFixed(4)}`);
  await page.keyboard.press('w');
  const flown = await pose();
  const step = sub(flown.position, zoomed.position), along = step.reduce((t, x, k) => t + x * zoomed.forward[k], 0);
  check(along > 0 && Math.abs(along - norm(step)) < 1e-4 * Math.max(1, norm(step)) &&
        norm(sub(sub(flown.target, zoomed.target), step)) < 1e-5, 'W flies forward, target and camera together', `step ${norm(step).toFixed(3)}`);
  await page.select('#viewpoints', '0');
  const back = await pose();
  check(norm(sub(back.position, start.position)) < 1e-4 && norm(sub(back.forward, start.forward)) < 1e-4,
        'choosing viewpoint 0 puts the camera back on the dataset pose', JSON.stringify(back.position));
  await settle();
}

// ---- the floor stays down: the run recorded the generated room's up (+z), and after drags of 40
// and 300 pixels, across and up and down, the world's +z still points up on screen (before the up
// axis, 40 px turned the room upside down and 300 px orbited under the floor)
{
  const up = await page.evaluate(() => window.ccgsViewer.state.info.up);
  check(up && up.axis === '+z', "the run recorded the room's up axis", JSON.stringify(up));
  const screenUp = () => page.evaluate(() => window.ccgsViewer.screenUp([0, 0, 1]));
  await page.click('#reset-view');
  const reset = await screenUp();
  check(reset[1] < -0.95, 'reset view shows the floor down', JSON.stringify(reset));
  for (const [dx, dy] of [[40, 0], [0, 40], [300, 0], [0, 300], [0, -300], [-300, 300]]) {
    await page.mouse.move(300 + 320, 240);
    await page.mouse.down();
    await page.mouse.move(300 + 320 + dx, 240 + dy, { steps: 6 });
    await page.mouse.up();
    const u = await screenUp();
    check(u[1] < -0.9 && Math.abs(u[0]) < 0.3, `after a drag of (${dx}, ${dy}) px the world's up points up on screen`,
          `screen direction (${u[0].toFixed(3)}, ${u[1].toFixed(3)})`);
  }
  await page.keyboard.press('e');
  check((await screenUp())[1] < -0.9, 'E flies along the up axis and keeps it up on screen');
  await page.evaluate((id) => window.ccgsViewer.select(id), expected.id);
  await page.click('#look-at');
  const looked = await page.evaluate((id) => {
    const o = window.ccgsViewer.state.objects.get(id);
    return { target: window.ccgsViewer.cameraPose().target, box: window.ccgsViewer.projectBox(id), min: o.bbox.min, max: o.bbox.max };
  }, expected.id);
  const inView = looked.box.x0 >= 0 && looked.box.x1 <= 640 && looked.box.y0 >= 0 && looked.box.y1 <= 480 &&
                 looked.box.x1 - looked.box.x0 > 40;
  check(inView && (await screenUp())[1] < -0.9, `look at selected frames object ${expected.id}, floor down`, JSON.stringify(looked.box));
  await page.click('#reset-view');
  await settle();
}

check(consoleErrors.length === 0, 'the viewer logged no console error', consoleErrors.join(' | '));

// ---- the server refuses paths outside the result folder (the refusals below log their own errors)
for (const p of ['/files/../../../../etc/passwd', '/files/%2e%2e/%2e%2e/%2e%2e/etc/passwd', '/vendor/..%2f..%2f..%2fsummary.json']) {
  const r = await rawGet(p);
  check(r.status === 403 && !r.body.includes('root:'), `refused ${p}`, `${r.status}`);
}
// The browser itself resolves the dots (to /etc/passwd, which the server does not have).
const inPage = await page.evaluate(async () => { const r = await fetch('/files/%2e%2e/%2e%2e/etc/passwd'); return [r.status, (await r.text()).includes('root:')]; });
check(inPage[0] >= 400 && !inPage[1], 'refused from the page too', `${inPage[0]}`);
check((await rawGet('/api/scene', { Host: 'rebound.example' })).status === 403, 'refused a foreign Host header');

// ---- changes need the token; with it, an edit goes through the server and save writes the field
const noToken = await page.evaluate(async (id) => (await fetch('/api/edit', { method: 'POST', body: JSON.stringify({ remove: [id] }) })).status, expected.id);
check(noToken === 403, 'an edit without the token is refused', `${noToken}`);
const before = info.gaussians;
await page.click('#remove');
await page.waitForFunction(() => window.ccgsViewer.state.info.version === 1 && window.ccgsViewer.state.loadedMs !== null &&
  window.ccgsViewer.state.loadedGaussians === window.ccgsViewer.state.info.gaussians, { timeout: 60000 });
const afterEdit = await page.evaluate(() => ({ n: window.ccgsViewer.state.info.gaussians, ids: window.ccgsViewer.state.info.objects.map((o) => o.id) }));
const removedCount = info.objects.find((o) => o.id === expected.id).gaussians;
check(afterEdit.n === before - removedCount && !afterEdit.ids.includes(expected.id), `removing object ${expected.id} in the page`,
      `${before} -> ${afterEdit.n} Gaussians`);
await page.click('#save');
await page.waitForFunction(() => document.getElementById('edit-note').textContent.startsWith('saved to'), { timeout: 30000 });
const saved = path.join(result, 'field_edited.ply');
const header = fs.existsSync(saved) ? fs.readFileSync(saved).subarray(0, 2000).toString('latin1') : '';
const vertices = Number((header.match(/element vertex (\d+)/) || [])[1]);
check(vertices === afterEdit.n, 'save writes the edited field', `${saved}: ${vertices} Gaussians`);

// ---- a rename in the object list goes through the scene graph into the saved field's sidecar
{
  const target = afterEdit.ids[0];
  await page.evaluate((id) => window.ccgsViewer.select(id), target);
  await page.$eval('#new-name', (el) => { el.value = 'reading lamp'; });
  await page.click('#rename');
  // The edit reloads the field (version 2); wait until every chunk is back before saving.
  await page.waitForFunction((id) => window.ccgsViewer.state.info.version === 2 && window.ccgsViewer.state.objects.get(id) &&
    window.ccgsViewer.state.objects.get(id).name === 'reading lamp' &&
    window.ccgsViewer.state.loadedGaussians === window.ccgsViewer.state.info.gaussians, { timeout: 60000 }, target);
  const row = await page.$eval(`#objects tr[data-id="${target}"]`, (tr) => tr.children[2].textContent);
  check(row === 'reading lamp', `renaming object ${target} in the object list`, row);
  await page.click('#save');
  await page.waitForFunction(() => document.getElementById('edit-note').textContent.startsWith('saved to'), { timeout: 60000 });
  const sidecar = path.join(result, 'field_edited.field.json');
  const names = fs.existsSync(sidecar) ? JSON.parse(fs.readFileSync(sidecar, 'utf8')).object_names || {} : {};
  check(names[String(target)] === 'reading lamp', 'the saved sidecar carries the name', JSON.stringify(names));
}

// ---- a taken port is a clear error
const second = spawnSync(tool, ['view', result, '--port', String(port)], { encoding: 'utf8', cwd: work, timeout: 30000 });
check(second.status === 1 && second.stderr.includes(`port ${port} on 127.0.0.1 is already in use`), 'a taken port is a clear error',
      `exit ${second.status}: ${second.stderr.trim()}`);

// ---- report.html (of the run, and of `ccgs eval field --report`) renders with every image
// loaded, no console error and no network request
run(['eval', 'field', 'result/field.ply', '--dataset', 'scene', '--test-every', '4', '--report', 'evaluation', '--quiet']);
for (const [name, reportPath, sections] of [
  ['run', path.join(result, 'report.html'), ['summary', 'training', 'association', 'objects', 'masks', 'exports']],
  ['eval field', path.join(work, 'evaluation', 'report.html'), ['summary', 'metrics', 'views', 'objects']],
]) {
  const reportErrors = [];
  const report = await browser.newPage();
  report.on('console', (m) => { if (m.type() === 'error') reportErrors.push(m.text()); });
  report.on('pageerror', (e) => reportErrors.push(e.message));
  report.on('request', (r) => { if (!r.url().startsWith('file:') && !r.url().startsWith('data:')) reportErrors.push('network request ' + r.url()); });
  await report.setViewport({ width: 1100, height: 900 });
  await report.goto('file://' + reportPath);
  const seen = await report.evaluate(async () => {
    const all = [...document.images];
    await Promise.all(all.map((im) => (im.complete ? null : new Promise((r) => { im.onload = im.onerror = r; }))));
    // Chart labels: no two of one chart's category labels overlap (their boxes on the page).
    let overlaps = [], labels = 0;
    for (const svg of document.querySelectorAll('svg')) {
      const boxes = [...svg.querySelectorAll('text.category')].map((t) => ({ text: t.textContent, r: t.getBoundingClientRect() }));
      labels += boxes.length;
      for (let i = 0; i < boxes.length; i++) {
        for (let j = i + 1; j < boxes.length; j++) {
          const a = boxes[i].r, b = boxes[j].r;
          if (a.left < b.right && b.left < a.right && a.top < b.bottom && b.top < a.bottom) overlaps.push(`${boxes[i].text} / ${boxes[j].text}`);
        }
      }
    }
    const metricsHeads = [...document.querySelectorAll('#metrics + table th')].map((th) => th.textContent);
    return { total: all.length, broken: all.filter((im) => !im.complete || im.naturalWidth === 0).length,
             svgs: document.querySelectorAll('svg').length, sections: [...document.querySelectorAll('h2[id]')].map((h) => h.id),
             overlaps, labels, metricsHeads };
  });
  check(seen.overlaps.length === 0, `the ${name} report's chart labels do not overlap`,
        `${seen.labels} labels${seen.overlaps.length ? ': ' + seen.overlaps.join('; ') : ''}`);
  if (seen.metricsHeads.length) {
    check(seen.metricsHeads.filter((t) => t.startsWith('measured on ')).length >= 1 &&
          seen.metricsHeads.some((t) => /held-out view/.test(t)),
          `the ${name} report's metrics say what they were measured on`, seen.metricsHeads.join(' | '));
  }
  check(seen.total > 0 && seen.broken === 0, `the ${name} report shows every image`, `${seen.total} images, ${seen.broken} broken`);
  check(sections.every((id) => seen.sections.includes(id)), `the ${name} report has its sections`, seen.sections.join(', '));
  check(reportErrors.length === 0, `the ${name} report logged no console error and made no network request`, reportErrors.join(' | '));
  await report.screenshot({ path: path.join(shots, `report_${name.replace(' ', '_')}.png`), fullPage: true });
  await report.close();
}

await browser.close();
const exited = new Promise((resolve) => viewer.child.on('exit', (code) => resolve(code)));
viewer.child.kill('SIGINT');
const code = await Promise.race([exited, new Promise((r) => setTimeout(() => r('still running'), 10000))]);
check(code === 130, 'Ctrl-C stops the viewer with exit status 130', `exit ${code}`);
if (code !== 130) viewer.child.kill('SIGKILL');
console.log(failures ? `${failures} check(s) failed` : 'all browser checks passed');
process.exit(failures ? 1 : 0);
