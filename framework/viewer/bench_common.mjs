// What the viewer benchmarks share: the random SH-degree-3 field they render, the chromium they
// drive, and the summary of repeated timings.
import fs from 'node:fs';
import path from 'node:path';
import { createRequire } from 'node:module';

// --name value pairs of argv, and bare --name flags (value true).
export function parseArgs(argv) {
  const args = {};
  for (let i = 0; i < argv.length; i++) {
    if (!argv[i].startsWith('--')) continue;
    const next = argv[i + 1];
    args[argv[i].slice(2)] = next === undefined || next.startsWith('--') ? true : (i++, next);
  }
  return args;
}

export function loadPuppeteer(modules) {
  return createRequire(path.join(modules, 'noop.js'))('puppeteer-core');
}

// Chromium's WebGL back end: its software renderer (SwiftShader) unless gpu is set.
export function chromiumArgs(gpu) {
  const gl = gpu ? ['--use-angle=vulkan', '--enable-features=Vulkan', '--ignore-gpu-blocklist']
                 : ['--use-angle=swiftshader', '--enable-unsafe-swiftshader'];
  return ['--no-sandbox', '--disable-dev-shm-usage', ...gl];
}

// The random field: `count` Gaussians in `objects` blobs (labels 1..objects) on a 5-wide grid in
// front of the camera at the origin (OpenCV axes: x right, y down, z forward; the blobs sit around
// z = 6), SH degree 3 (DC from the label, higher bands random with standard deviation `sh`, so
// the view-dependent terms matter in a fidelity comparison), isotropic scale `scale` and opacity
// sigmoid(2.0). Written as a 3DGS PLY with an int `label` column. Deterministic for given options.
export const FIELD_PROPERTIES = ['x', 'y', 'z', 'nx', 'ny', 'nz', 'f_dc_0', 'f_dc_1', 'f_dc_2',
  ...Array.from({ length: 45 }, (_, i) => `f_rest_${i}`), 'opacity', 'scale_0', 'scale_1', 'scale_2',
  'rot_0', 'rot_1', 'rot_2', 'rot_3'];

export function writeBenchField(file, { count, objects = 20, scale = 0.01, spread = 0.4, sh = 0.05 }) {
  const header = `ply\nformat binary_little_endian 1.0\nelement vertex ${count}\n` +
    FIELD_PROPERTIES.map((n) => `property float ${n}\n`).join('') + 'property int label\nend_header\n';
  const row = FIELD_PROPERTIES.length * 4 + 4;
  const body = Buffer.alloc(count * row);
  let seed = 1;
  const random = () => ((seed = (seed * 1664525 + 1013904223) >>> 0) / 4294967296);
  const gauss = () => Math.sqrt(-2 * Math.log(random() + 1e-12)) * Math.cos(2 * Math.PI * random());
  const logScale = Math.log(scale);
  const f = new Float32Array(FIELD_PROPERTIES.length);
  for (let i = 0; i < count; i++) {
    const label = 1 + (i % objects);
    const cx = ((label - 1) % 5) * 1.5 - 3, cy = Math.floor((label - 1) / 5) * 1.5 - 2.25;
    f.fill(0);
    f[0] = cx + spread * gauss(); f[1] = cy + spread * gauss(); f[2] = 6 + spread * gauss();
    for (let c = 0; c < 3; c++) f[6 + c] = (((label * (c + 3) * 37) % 255) / 255 - 0.5) / 0.28209479;
    for (let k = 0; k < 45; k++) f[9 + k] = sh * gauss();
    f[54] = 2.0;
    f[55] = f[56] = f[57] = logScale;
    f[58] = 1;
    const o = i * row;
    for (let k = 0; k < f.length; k++) body.writeFloatLE(f[k], o + k * 4);
    body.writeInt32LE(label, o + FIELD_PROPERTIES.length * 4);
  }
  fs.writeFileSync(file, Buffer.concat([Buffer.from(header), body]));
}

// {min, median, max} of the finite numbers in `values` (null when there are none).
export function spread(values) {
  const v = values.filter(Number.isFinite).sort((a, b) => a - b);
  if (!v.length) return null;
  const median = v.length % 2 ? v[(v.length - 1) / 2] : (v[v.length / 2 - 1] + v[v.length / 2]) / 2;
  return { min: v[0], median, max: v[v.length - 1] };
}

// Installed in a page before its scripts run: watches the WebGL2 canvas `selector` names and
// records when at least `fraction` of its pixels first differ from black by more than 24/255 in
// some channel, i.e. when splats are first on the canvas, whatever the page's own code says.
// Every animation frame it asks for a copy of the drawing buffer (readPixels into a pixel buffer,
// then a fence), and reads the copy once the fence has passed, so it never stalls the page
// waiting for the GPU (a canvas snapshot through drawImage costs a software renderer more than a
// frame). The page must keep its drawing buffer (preserveDrawingBuffer). Result in
// window.__firstVisible: {ms (performance.now() from navigation start when the copy that first
// showed splats was taken), lit (the fraction of pixels lit in it)}.
export function installFirstVisibleProbe(selector, fraction) {
  window.__firstVisible = { ms: null, lit: 0 };
  const getContext = HTMLCanvasElement.prototype.getContext;
  let gl = null;
  HTMLCanvasElement.prototype.getContext = function (type, ...rest) {
    const context = getContext.call(this, type, ...rest);
    if (!gl && type === 'webgl2' && context && this.matches(selector)) gl = context;
    return context;
  };
  let buffer = null, bytes = 0, fence = null, takenMs = 0, pixels = null;
  // Runs f with the pixel buffer bound (and the default framebuffer to read from), then puts back
  // the page's own bindings, so the page's cached GL state stays true.
  const withBuffer = (f) => {
    const pack = gl.getParameter(gl.PIXEL_PACK_BUFFER_BINDING), read = gl.getParameter(gl.READ_FRAMEBUFFER_BINDING);
    gl.bindBuffer(gl.PIXEL_PACK_BUFFER, buffer);
    gl.bindFramebuffer(gl.READ_FRAMEBUFFER, null);
    f();
    gl.bindBuffer(gl.PIXEL_PACK_BUFFER, pack);
    gl.bindFramebuffer(gl.READ_FRAMEBUFFER, read);
  };
  const tick = () => {
    if (gl && fence === null && gl.drawingBufferWidth > 2) {
      const w = gl.drawingBufferWidth, h = gl.drawingBufferHeight;
      if (!buffer) buffer = gl.createBuffer();
      withBuffer(() => {
        if (bytes !== w * h * 4) {
          bytes = w * h * 4;
          gl.bufferData(gl.PIXEL_PACK_BUFFER, bytes, gl.STREAM_READ);
          pixels = new Uint8Array(bytes);
        }
        gl.readPixels(0, 0, w, h, gl.RGBA, gl.UNSIGNED_BYTE, 0);
      });
      fence = gl.fenceSync(gl.SYNC_GPU_COMMANDS_COMPLETE, 0);
      gl.flush();
      takenMs = performance.now();
    } else if (gl && fence !== null && gl.getSyncParameter(fence, gl.SYNC_STATUS) === gl.SIGNALED) {
      gl.deleteSync(fence);
      fence = null;
      withBuffer(() => gl.getBufferSubData(gl.PIXEL_PACK_BUFFER, 0, pixels));
      // Every other pixel of every other row: a quarter of the work, the same answer for splats
      // a few pixels wide.
      const w = gl.drawingBufferWidth, h = gl.drawingBufferHeight;
      let lit = 0, seen = 0;
      for (let y = 0; y < h; y += 2) {
        for (let i = y * w * 4, end = (y + 1) * w * 4; i < end; i += 8, seen++) {
          if (pixels[i] > 24 || pixels[i + 1] > 24 || pixels[i + 2] > 24) lit++;
        }
      }
      if (lit >= fraction * seen) {
        window.__firstVisible = { ms: takenMs, lit: lit / seen };
        gl.deleteBuffer(buffer);
        return;
      }
    }
    requestAnimationFrame(tick);
  };
  requestAnimationFrame(tick);
}
