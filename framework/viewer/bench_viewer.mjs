// Benchmark of `ccgs view` in headless chromium: writes a random field of --gaussians Gaussians
// (SH degree 3, --objects labelled blobs) as field.ply, serves it, and opens the page --runs
// times, each in a fresh browser. Per run it measures when splats first show on the canvas (a
// probe reads the canvas pixels every frame; not a page event) and what that time is made of:
// the renderer's modules and WebGL context, the first chunk's server encode and transfer, its
// reading on the page into the renderer's splat resource, the first frame. After the last run has every chunk, the frame rate
// while the camera orbits (--seconds 0 leaves that out). Prints one JSON object: each run, then
// min / median / max.
// The GL back end is chromium's software renderer unless --gpu is given.
//
//   node framework/viewer/bench_viewer.mjs --tool build/bin/ccgs --gaussians 1000000 [--runs 5]
//       [--seconds 10] [--size 1280x720] [--modules .deps/viewer/node_modules]
//       [--chromium /usr/bin/chromium] [--gpu] [--field FIELD.ply]
import { spawn, spawnSync } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { chromiumArgs, installFirstVisibleProbe, loadPuppeteer, parseArgs, spread, writeBenchField } from './bench_common.mjs';

const here = path.dirname(fileURLToPath(import.meta.url));
const args = parseArgs(process.argv.slice(2));
const tool = path.resolve(args.tool || 'build/bin/ccgs');
const count = Number(args.gaussians || 1000000);
const runs = Math.max(1, Number(args.runs || 5));
const seconds = Number(args.seconds || 10);
const [width, height] = String(args.size || '1280x720').split('x').map(Number);
const puppeteer = loadPuppeteer(path.resolve(args.modules || path.join(here, '../../.deps/viewer/node_modules')));

// --field FILE serves that field instead (any 3DGS PLY; --gaussians is then ignored).
const dir = fs.mkdtempSync(path.join(os.tmpdir(), 'ccgs-bench-viewer-'));
if (args.field) fs.symlinkSync(path.resolve(args.field), path.join(dir, 'field.ply'));
else writeBenchField(path.join(dir, 'field.ply'), { count, objects: Number(args.objects || 20) });

// ---- the server: how long `ccgs view` takes to read the field and print its URL
const serverStart = Date.now();
const child = spawn(tool, ['--quiet', 'view', dir, '--port', '0']);
process.on('exit', () => {
  if (child.exitCode === null) child.kill('SIGKILL');
  fs.rmSync(dir, { recursive: true, force: true });
});
let out = '';
child.stdout.on('data', (d) => { out += d; });
const url = await new Promise((resolve, reject) => {
  const timer = setInterval(() => {
    const m = out.match(/http:\/\/127\.0\.0\.1:\d+\/\?token=[0-9a-f]+/);
    if (m) { clearInterval(timer); resolve(m[0]); }
  }, 10);
  child.on('exit', (code) => reject(new Error(`ccgs view exited ${code}`)));
});
const serverReadyMs = Date.now() - serverStart;

// What one page load's timings are, read in the page once splats have shown.
function pageTimings() {
  const s = window.ccgsViewer.state;
  const entries = performance.getEntriesByType('resource');
  const chunk = entries.find((e) => new URL(e.name).pathname === '/api/chunk/0.ply');
  const vendor = entries.filter((e) => new URL(e.name).pathname.startsWith('/vendor/'));
  const encode = chunk && chunk.serverTiming.find((t) => t.name === 'encode');
  const round = (x) => (x === null || x === undefined ? null : Math.round(x));
  return {
    gaussians: s.info.gaussians,
    first_visible_ms: round(window.__firstVisible.ms),
    first_visible_lit: Number(window.__firstVisible.lit.toFixed(4)),
    modules_fetched_ms: round(Math.max(...vendor.map((e) => e.responseEnd))),
    renderer_ready_ms: round(s.rendererMs),
    chunk0_request_ms: round(chunk && chunk.requestStart),
    chunk0_encode_ms: encode ? Number(encode.duration.toFixed(1)) : null,
    chunk0_received_ms: round(chunk && chunk.responseEnd),
    chunk0_bytes: chunk ? chunk.encodedBodySize : null,
    chunk0_parse_start_ms: round(s.firstParseStartMs),
    chunk0_parsed_ms: round(s.firstParsedMs),
    first_frame_submitted_ms: round(s.firstFrameMs),
    longest_task_before_first_visible_ms: round(Math.max(0, ...window.__longTasks
      .filter((t) => t.startTime < window.__firstVisible.ms).map((t) => t.duration))),
  };
}

const results = [];
let fps = null, allChunksMs = null, chunks = null, renderer = null, gaussians = null;
let longestTaskWhileLoading = null, longTasksWhileLoading = null, memory = null;
for (let r = 0; r < runs; r++) {
  const browser = await puppeteer.launch({ executablePath: args.chromium || '/usr/bin/chromium', headless: true,
    args: chromiumArgs(Boolean(args.gpu)) });
  try {
    const page = await browser.newPage();
    await page.setViewport({ width: width + 300, height });  // the object panel is 300 px wide
    await page.evaluateOnNewDocument(installFirstVisibleProbe, '#canvas', 0.001);
    // The page's long tasks (over 50 ms on its thread, when it answers no input): how long the
    // page is unresponsive while it loads.
    await page.evaluateOnNewDocument(() => {
      window.__longTasks = [];
      new PerformanceObserver((list) => window.__longTasks.push(...list.getEntries())).observe({ type: 'longtask', buffered: true });
    });
    await page.goto(url);
    await page.waitForFunction(() => window.__firstVisible && window.__firstVisible.ms !== null && window.ccgsViewer,
      { timeout: 120000, polling: 50 });
    const { gaussians: served, ...timings } = await page.evaluate(pageTimings);
    gaussians = served;
    results.push(timings);
    if (r === runs - 1 && seconds > 0) {
      await page.evaluate(() => window.ccgsViewer.ready);
      ({ allChunksMs, chunks, renderer, longestTaskWhileLoading, longTasksWhileLoading } = await page.evaluate(() => {
        const g = document.getElementById('canvas').getContext('webgl2');
        const d = g.getExtension('WEBGL_debug_renderer_info');
        const loading = window.__longTasks.filter((t) => t.startTime < window.ccgsViewer.state.loadedMs).map((t) => t.duration);
        return { allChunksMs: Math.round(window.ccgsViewer.state.loadedMs), chunks: window.ccgsViewer.state.info.chunks,
                 longestTaskWhileLoading: Math.round(Math.max(0, ...loading)),
                 longTasksWhileLoading: loading.length,
                 renderer: d ? g.getParameter(d.UNMASKED_RENDERER_WEBGL) : 'unknown' };
      }));
      // Memory with the whole field on the page: the page's JavaScript heap (typed arrays included)
      // and the resident memory of the browser's renderer and GPU processes (Linux: ps).
      memory = { js_heap_mb: Math.round((await page.evaluate(() => performance.memory.usedJSHeapSize)) / 1048576) };
      const ps = spawnSync('ps', ['-eo', 'pid=,ppid=,rss=,args='], { encoding: 'utf8' }).stdout.trim().split('\n')
        .map((l) => l.trim().split(/\s+/)).map(([pid, ppid, rss, ...argv]) => ({ pid: Number(pid), ppid: Number(ppid), rss: Number(rss), args: argv.join(' ') }));
      const ours = new Set([browser.process().pid]);  // this browser's process tree
      for (let grown = true; grown;) {
        grown = false;
        for (const p of ps) if (ours.has(p.ppid) && !ours.has(p.pid)) { ours.add(p.pid); grown = true; }
      }
      for (const type of ['renderer', 'gpu-process']) {
        const kb = ps.filter((p) => ours.has(p.pid) && p.args.includes(`--type=${type}`)).reduce((sum, p) => sum + p.rss, 0);
        memory[`${type.replace('-process', '')}_rss_mb`] = Math.round(kb / 1024);
      }
      fps = await page.evaluate((s) => window.ccgsViewer.measureFps(s), seconds);
    }
  } finally {
    await browser.close();
  }
}
child.kill('SIGTERM');

const summary = Object.fromEntries(Object.keys(results[0]).map((k) => [k, spread(results.map((x) => x[k]))]));
console.log(JSON.stringify({
  gaussians, canvas: `${width}x${height}`, renderer, cpus: os.cpus().length, load_average: os.loadavg().map((x) => Number(x.toFixed(2))),
  server_ready_ms: serverReadyMs, runs: results, summary, chunks, all_chunks_ms: allChunksMs,
  longest_task_while_loading_ms: longestTaskWhileLoading, long_tasks_while_loading: longTasksWhileLoading, memory, fps: fps === null ? null : Number(fps.toFixed(2)),
}, null, 2));
