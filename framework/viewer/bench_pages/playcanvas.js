// bench_renderers.mjs: the field /field.ply in PlayCanvas's engine (its gsplat component at its
// defaults: CPU-sorted raster on WebGL2, SH up to degree 3), on a fixed-size canvas, no
// antialiasing, black background.
import * as pc from 'playcanvas';

const params = new URLSearchParams(location.search);
const [width, height] = params.get('size').split('x').map(Number);
const canvas = document.getElementById('canvas');
const app = new pc.Application(canvas, {
  graphicsDeviceOptions: { deviceTypes: ['webgl2'], antialias: false, alpha: false, preserveDrawingBuffer: true },
});
app.setCanvasFillMode(pc.FILLMODE_NONE, width, height);
app.setCanvasResolution(pc.RESOLUTION_FIXED, width, height);
canvas.style.width = `${width}px`;
canvas.style.height = `${height}px`;
const camera = new pc.Entity('camera');
camera.addComponent('camera', { clearColor: new pc.Color(0, 0, 0, 1), fov: 60, nearClip: 0.01, farClip: 1000 });
app.root.addChild(camera);
app.start();

const asset = new pc.Asset('field', 'gsplat', { url: '/field.ply' });
const loaded = new Promise((resolve, reject) => {
  asset.once('load', resolve);
  asset.once('error', (e) => reject(new Error(String(e))));
});
app.assets.add(asset);
app.assets.load(asset);
const splats = new pc.Entity('field');
splats.setLocalEulerAngles(180, 0, 0);  // OpenCV field axes -> y up, looking down -z
app.root.addChild(splats);

const gl = app.graphicsDevice.gl;
const pixel = new Uint8Array(4);
// Frames as the engine draws them (its own animation-frame loop); while `finishFrames`, a pixel
// read back after each waits for the GPU, so a frame counts only once drawn.
let frames = 0, finishFrames = true;
app.on('frameend', () => {
  if (finishFrames) gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, pixel);
  frames++;
});
const framesFrom = (n) => new Promise((resolve) => {
  const until = frames + n;
  const check = () => (frames >= until ? resolve() : requestAnimationFrame(check));
  check();
});

let orbit = null;  // {centre, step} while fps() runs
app.on('update', () => {
  if (!orbit) return;
  const p = camera.getPosition().clone().sub(orbit.centre);
  const c = Math.cos(0.01), s = Math.sin(0.01);
  camera.setPosition(orbit.centre.x + c * p.x + s * p.z, orbit.centre.y + p.y, orbit.centre.z - s * p.x + c * p.z);
  camera.lookAt(orbit.centre);
});

window.bench = {
  ready: loaded.then(async () => {
    splats.addComponent('gsplat', { asset });
    await framesFrom(3);
  }),
  setView(matrix, fov) {
    const m = new pc.Mat4();
    m.set(matrix);
    camera.setPosition(m.getTranslation());
    camera.setRotation(new pc.Quat().setFromMat4(m));
    camera.camera.fov = fov;
  },
  // The engine sorts in a worker: draw a second's worth of frames (and at least 20) for it to
  // catch up with the camera.
  async settle() {
    const start = performance.now();
    do await framesFrom(5); while (performance.now() - start < 1000 || frames < 20);
  },
  async fps(seconds, target, finished) {
    orbit = { centre: new pc.Vec3(...target) };
    finishFrames = finished;
    const start = performance.now(), first = frames;
    await new Promise((resolve) => setTimeout(resolve, seconds * 1000));
    const n = frames - first, ms = performance.now() - start;
    orbit = null;
    finishFrames = true;
    return (n * 1000) / ms;
  },
};
