// Which WebGL splat renderer `ccgs view` should use: PlayCanvas's engine (what it uses) or Spark 2
// (on three.js), measured in headless chromium on the same SH-degree-3 field.
// For each --counts field (random blobs, bench_common.mjs) and each renderer it reports
//   - load_ms: from navigation to the whole field loaded (each renderer's own PLY loader) and three
//     frames drawn;
//   - fps: frames per second while the camera orbits (--seconds each): fps_paced one frame per
//     animation frame as an interactive page draws (the browser paces them by what the GPU
//     finishes), fps_finished each frame also waited for (a pixel read back) before the next;
//   - fidelity: PSNR and SSIM of the renderer's picture against ccgs's own CPU render of the
//     same cameras (two views, 1280x720 unless --size says otherwise), both computed by
//     `ccgs eval field`: the renderer's screenshots become the "ground truth" images of a COLMAP
//     dataset holding those cameras, so the metrics and the camera model are ccgs's own.
// Needs Spark and three.js: scripts/install_viewer --compare. Prints one JSON object. The GL back
// end is chromium's software renderer unless --gpu is given.
//
//   node framework/viewer/bench_renderers.mjs --tool build/bin/ccgs [--counts 100000,1000000]
//       [--seconds 10] [--size 1280x720] [--renderers spark,playcanvas] [--sh 0.2]
//       [--modules .deps/viewer/node_modules] [--chromium /usr/bin/chromium] [--gpu] [--keep DIR]
//       [--spark-options '{"maxStdDev": 3}']   (SparkRenderer options to try instead of its defaults)
import { spawnSync } from 'node:child_process';
import fs from 'node:fs';
import http from 'node:http';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { chromiumArgs, loadPuppeteer, parseArgs, writeBenchField } from './bench_common.mjs';

const here = path.dirname(fileURLToPath(import.meta.url));
const args = parseArgs(process.argv.slice(2));
const tool = path.resolve(args.tool || 'build/bin/ccgs');
const counts = String(args.counts || '100000,1000000').split(',').map(Number);
const seconds = Number(args.seconds || 10);
const [width, height] = String(args.size || '1280x720').split('x').map(Number);
const renderers = String(args.renderers || 'spark,playcanvas').split(',');
const modules = path.resolve(args.modules || path.join(here, '../../.deps/viewer/node_modules'));
const puppeteer = loadPuppeteer(modules);
const work = args.keep ? path.resolve(args.keep) : fs.mkdtempSync(path.join(os.tmpdir(), 'ccgs-bench-renderers-'));
fs.mkdirSync(work, { recursive: true });
if (!args.keep) process.on('exit', () => fs.rmSync(work, { recursive: true, force: true }));

const vendor = {
  'three.module.js': 'three/build/three.module.js', 'three.core.js': 'three/build/three.core.js',
  'Pass.js': 'three/examples/jsm/postprocessing/Pass.js', 'spark.module.js': '@sparkjsdev/spark/dist/spark.module.js',
  'playcanvas.mjs': 'playcanvas/build/playcanvas.mjs',
};
for (const [name, file] of [['spark', 'spark.module.js'], ['playcanvas', 'playcanvas.mjs']]) {
  if (renderers.includes(name) && !fs.existsSync(path.join(modules, vendor[file]))) {
    console.error(`bench_renderers: ${path.join(modules, vendor[file])} is missing; run scripts/install_viewer --compare`);
    process.exit(1);
  }
}

// ---- the cameras (OpenCV: x right, y down, z forward), both looking at the blobs' centre
const f = 0.7 * width;  // fits the 7.5 x 6 grid of blobs at depth 6 in a 16:9 frame
const target = [0, 0, 6];
function lookAt(eye) {
  const sub = (a, b) => a.map((x, i) => x - b[i]);
  const unit = (a) => { const n = Math.hypot(...a); return a.map((x) => x / n); };
  const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
  const forward = unit(sub(target, eye)), right = unit(cross(forward, [0, -1, 0])), down = cross(forward, right);
  return { eye, rotation: [right, down, forward] };  // rows: world-to-camera rotation
}
const views = [{ name: 'front', ...lookAt([0, 0, 0]) }, { name: 'oblique', ...lookAt([-2.5, -1.2, 0.8]) }];

// A camera's three.js world matrix (column major): cam_to_world between the axis flips
// diag(1, -1, -1) of the field (the pages turn it 180 degrees about x) and of the camera.
function threeMatrix(view) {
  const [r, d, fw] = view.rotation, e = view.eye, s = [1, -1, -1];
  const m = new Array(16).fill(0);
  for (let i = 0; i < 3; i++) {
    const row = [r[i] * s[i] * s[0], d[i] * s[i] * s[1], fw[i] * s[i] * s[2]];  // (F R^T F)[i][j]
    for (let j = 0; j < 3; j++) m[j * 4 + i] = row[j];
    m[12 + i] = s[i] * e[i];
  }
  m[15] = 1;
  return m;
}
const fovDegrees = (2 * Math.atan(height / (2 * f)) * 180) / Math.PI;

// A COLMAP text model of the views (PINHOLE, principal point at the image centre: COLMAP's pixel
// centres sit at +0.5) with `images` (name -> PNG bytes) as its pictures.
function writeDataset(dir, images) {
  fs.mkdirSync(path.join(dir, 'sparse/0'), { recursive: true });
  fs.mkdirSync(path.join(dir, 'images'), { recursive: true });
  fs.writeFileSync(path.join(dir, 'sparse/0/cameras.txt'), `1 PINHOLE ${width} ${height} ${f} ${f} ${width / 2} ${height / 2}\n`);
  const lines = views.map((v, i) => {
    const R = v.rotation, t = R.map((row) => -(row[0] * v.eye[0] + row[1] * v.eye[1] + row[2] * v.eye[2]));
    // Rotation matrix to quaternion (w x y z); these rotations are far from 180 degrees.
    const w = Math.sqrt(Math.max(0, 1 + R[0][0] + R[1][1] + R[2][2])) / 2;
    const q = [w, (R[2][1] - R[1][2]) / (4 * w), (R[0][2] - R[2][0]) / (4 * w), (R[1][0] - R[0][1]) / (4 * w)];
    return `${i + 1} ${q.join(' ')} ${t.join(' ')} 1 ${v.name}.png\n\n`;
  });
  fs.writeFileSync(path.join(dir, 'sparse/0/images.txt'), lines.join(''));
  for (const [name, png] of Object.entries(images)) fs.writeFileSync(path.join(dir, 'images', name), png);
}

// PSNR / SSIM of ccgs's render of `field` against the dataset's pictures.
function ccgsScores(field, dataset) {
  const r = spawnSync(tool, ['--quiet', 'eval', 'field', field, '--dataset', dataset, '--test-every', '0', '--json'],
    { encoding: 'utf8', maxBuffer: 1 << 26 });
  if (r.status !== 0) throw new Error(`ccgs eval field failed (${r.status}): ${r.stderr}`);
  const scores = JSON.parse(r.stdout);
  return { psnr: Number(scores.psnr.toFixed(2)), ssim: Number(scores.ssim.toFixed(4)) };
}

// ---- the server: the page, the two renderers' modules (bench_pages/) and their libraries, and
// the current field
let fieldPath = null;
const server = http.createServer((req, res) => {
  const url = new URL(req.url, 'http://localhost');
  let file = null, type = 'text/javascript';
  if (url.pathname === '/field.ply') [file, type] = [fieldPath, 'application/octet-stream'];
  else if (url.pathname.startsWith('/vendor/') && vendor[url.pathname.slice(8)]) file = path.join(modules, vendor[url.pathname.slice(8)]);
  else if (url.pathname === '/page.html') [file, type] = [path.join(here, 'bench_pages/page.html'), 'text/html'];
  else if (/^\/(spark|playcanvas)\.js$/.test(url.pathname)) file = path.join(here, 'bench_pages', url.pathname);
  if (!file) { res.writeHead(404); res.end(); return; }
  res.writeHead(200, { 'Content-Type': type, 'Content-Length': fs.statSync(file).size });
  fs.createReadStream(file).pipe(res);
});
await new Promise((resolve) => server.listen(0, '127.0.0.1', resolve));
const base = `http://127.0.0.1:${server.address().port}`;

const results = [];
for (const count of counts) {
  fieldPath = path.join(work, `field_${count}.ply`);
  writeBenchField(fieldPath, { count, sh: Number(args.sh || 0.2) });
  for (const name of renderers) {
    const browser = await puppeteer.launch({ executablePath: args.chromium || '/usr/bin/chromium', headless: true,
      args: chromiumArgs(Boolean(args.gpu)), protocolTimeout: 600000 });
    try {
      const page = await browser.newPage();
      const errors = [];
      page.on('pageerror', (e) => errors.push(e.message));
      page.on('console', (m) => { if (m.type() === 'error') errors.push(m.text()); });
      await page.setViewport({ width, height });
      const t0 = Date.now();
      const extra = name === 'spark' && args['spark-options'] ? `&spark=${encodeURIComponent(args['spark-options'])}` : '';
      await page.goto(`${base}/page.html?renderer=${name}&size=${width}x${height}${extra}`);
      await page.waitForFunction(() => window.bench, { timeout: 60000 });
      await page.evaluate(() => window.bench.ready);
      const loadMs = Date.now() - t0;
      // The pictures: each view drawn until the renderer's sort has caught up and two
      // screenshots agree.
      const images = {};
      for (const view of views) {
        await page.evaluate((m, fov) => window.bench.setView(m, fov), threeMatrix(view), fovDegrees);
        let shot = null;
        for (let tries = 0; tries < 8; tries++) {
          await page.evaluate(() => window.bench.settle());
          const next = await page.screenshot({ type: 'png', clip: { x: 0, y: 0, width, height } });
          if (shot && Buffer.compare(shot, next) === 0) break;
          shot = next;
        }
        images[`${view.name}.png`] = shot;
      }
      const dataset = path.join(work, `${name}_${count}`);
      writeDataset(dataset, images);
      await page.evaluate((m, fov) => window.bench.setView(m, fov), threeMatrix(views[0]), fovDegrees);
      const centre = [target[0], -target[1], -target[2]];
      const paced = await page.evaluate((s, t) => window.bench.fps(s, t, false), seconds, centre);
      await page.evaluate((m, fov) => window.bench.setView(m, fov), threeMatrix(views[0]), fovDegrees);
      const finished = await page.evaluate((s, t) => window.bench.fps(s, t, true), seconds, centre);
      const renderer = await page.evaluate(() => {
        const g = document.getElementById('canvas').getContext('webgl2');
        const d = g && g.getExtension('WEBGL_debug_renderer_info');
        return d ? g.getParameter(d.UNMASKED_RENDERER_WEBGL) : 'unknown';
      });
      results.push({ renderer: name, gaussians: count, load_ms: loadMs,
        fps_paced: Number(paced.toFixed(2)), fps_finished: Number(finished.toFixed(2)),
        ...ccgsScores(fieldPath, dataset), gl: renderer, page_errors: errors });
    } finally {
      await browser.close();
    }
  }
}
server.close();
console.log(JSON.stringify({ canvas: `${width}x${height}`, seconds, cpus: os.cpus().length,
  load_average: os.loadavg().map((x) => Number(x.toFixed(2))), versions: Object.fromEntries(['three', '@sparkjsdev/spark', 'playcanvas']
    .filter((p) => fs.existsSync(path.join(modules, p, 'package.json')))
    .map((p) => [p, JSON.parse(fs.readFileSync(path.join(modules, p, 'package.json'), 'utf8')).version])),
  results }, null, 2));
