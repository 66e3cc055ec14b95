// Benchmark of `ccgs view` in headless chromium: writes a random field of --gaussians Gaussians
// (SH degree 3, --objects labelled blobs) as field.ply, serves it, and measures how long the page
// takes to show its first splats and every chunk, then the frame rate while the camera orbits.
// Prints one JSON object. The GL back end is chromium's software renderer unless --gpu is given.
//
//   node framework/viewer/bench_viewer.mjs --tool build/bin/ccgs --gaussians 1000000 [--seconds 10]
//       [--size 1280x720] [--modules .deps/viewer/node_modules] [--chromium /usr/bin/chromium] [--gpu]
import { spawn } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { createRequire } from 'node:module';
import { fileURLToPath } from 'node:url';

const here = path.dirname(fileURLToPath(import.meta.url));
const argv = process.argv.slice(2);
const flag = (name) => argv.includes('--' + name);
const option = (name, fallback) => (argv.indexOf('--' + name) >= 0 ? argv[argv.indexOf('--' + name) + 1] : fallback);
const tool = path.resolve(option('tool', 'build/bin/ccgs'));
const count = Number(option('gaussians', '1000000'));
const objects = Number(option('objects', '20'));
const seconds = Number(option('seconds', '10'));
const [width, height] = option('size', '1280x720').split('x').map(Number);
const modules = path.resolve(option('modules', path.join(here, '../../.deps/viewer/node_modules')));
const puppeteer = createRequire(path.join(modules, 'noop.js'))('puppeteer-core');

// ---- a random field: blobs of Gaussians on a 5x4 grid, SH degree 3 (62 floats + int label each)
const dir = fs.mkdtempSync(path.join(os.tmpdir(), 'ccgs-bench-viewer-'));
const names = ['x', 'y', 'z', 'nx', 'ny', 'nz', 'f_dc_0', 'f_dc_1', 'f_dc_2',
  ...Array.from({ length: 45 }, (_, i) => `f_rest_${i}`), 'opacity', 'scale_0', 'scale_1', 'scale_2', 'rot_0', 'rot_1', 'rot_2', 'rot_3'];
const header = `ply\nformat binary_little_endian 1.0\nelement vertex ${count}\n` +
  names.map((n) => `property float ${n}\n`).join('') + 'property int label\nend_header\n';
const row = names.length * 4 + 4;
const body = Buffer.alloc(count * row);
let seed = 1;
const random = () => ((seed = (seed * 1664525 + 1013904223) >>> 0) / 4294967296);
const gauss = () => Math.sqrt(-2 * Math.log(random() + 1e-12)) * Math.cos(2 * Math.PI * random());
for (let i = 0; i < count; i++) {
  const label = 1 + (i % objects), cx = ((label - 1) % 5) * 1.5 - 3, cy = Math.floor((label - 1) / 5) * 1.5 - 2.25;
  const o = i * row;
  const f = [cx + 0.4 * gauss(), cy + 0.4 * gauss(), 6 + 0.4 * gauss(), 0, 0, 0,
    ...[0, 1, 2].map((c) => (((label * (c + 3) * 37) % 255) / 255 - 0.5) / 0.28209479),
    ...Array.from({ length: 45 }, () => 0.05 * gauss()), 2.0, Math.log(0.01), Math.log(0.01), Math.log(0.01), 1, 0, 0, 0];
  for (let k = 0; k < f.length; k++) body.writeFloatLE(f[k], o + k * 4);
  body.writeInt32LE(label, o + names.length * 4);
}
fs.writeFileSync(path.join(dir, 'field.ply'), Buffer.concat([Buffer.from(header), body]));

// ---- serve it and load the page
const child = spawn(tool, ['--quiet', 'view', dir, '--port', '0']);
process.on('exit', () => { if (child.exitCode === null) child.kill('SIGKILL'); });
let out = '';
child.stdout.on('data', (d) => { out += d; });
const url = await new Promise((resolve, reject) => {
  const timer = setInterval(() => {
    const m = out.match(/http:\/\/127\.0\.0\.1:\d+\/\?token=[0-9a-f]+/);
    if (m) { clearInterval(timer); resolve(m[0]); }
  }, 20);
  child.on('exit', (code) => reject(new Error(`ccgs view exited ${code}`)));
});
const gl = flag('gpu') ? ['--use-angle=vulkan', '--enable-features=Vulkan', '--ignore-gpu-blocklist']
                       : ['--use-angle=swiftshader', '--enable-unsafe-swiftshader'];
const browser = await puppeteer.launch({ executablePath: option('chromium', '/usr/bin/chromium'), headless: true,
  args: ['--no-sandbox', '--disable-dev-shm-usage', ...gl] });
const page = await browser.newPage();
await page.setViewport({ width: width + 300, height });
await page.goto(url);
await page.evaluate(() => window.ccgsViewer.ready);
const timing = await page.evaluate(() => ({
  scene_ms: window.ccgsViewer.state.sceneMs,
  first_chunk_fetched_ms: window.ccgsViewer.state.firstChunkMs,
  first_chunk_parsed_ms: window.ccgsViewer.state.firstParsedMs,
  first_frame_ms: window.ccgsViewer.state.firstFrameMs,
  all_chunks_ms: window.ccgsViewer.state.loadedMs,
  chunks: window.ccgsViewer.state.info.chunks,
  // When each request of the page finished, from page start (what the first frame waits for).
  requests_ms: Object.fromEntries(performance.getEntriesByType('resource').slice(0, 12)
    .map((e) => [new URL(e.name).pathname, Math.round(e.responseEnd)])),
  renderer: (() => {
    const g = document.getElementById('canvas').getContext('webgl2');
    const d = g.getExtension('WEBGL_debug_renderer_info');
    return d ? g.getParameter(d.UNMASKED_RENDERER_WEBGL) : 'unknown';
  })(),
}));
const fps = await page.evaluate((s) => window.ccgsViewer.measureFps(s), seconds);
await browser.close();
child.kill('SIGTERM');
fs.rmSync(dir, { recursive: true, force: true });
console.log(JSON.stringify({ gaussians: count, canvas: `${width}x${height}`, ...timing, fps: Number(fps.toFixed(2)),
  cpus: os.cpus().length }, null, 2));
