// bench_renderers.mjs: the field /field.ply in Spark 2 on three.js, on a fixed-size canvas, the
// way `ccgs view` draws it (SparkRenderer defaults, no antialiasing, black background).
import * as THREE from 'three';
import { SparkRenderer, SplatMesh } from '@sparkjsdev/spark';

const params = new URLSearchParams(location.search);
const [width, height] = params.get('size').split('x').map(Number);
const canvas = document.getElementById('canvas');
const renderer = new THREE.WebGLRenderer({ canvas, antialias: false, preserveDrawingBuffer: true });
renderer.setPixelRatio(1);
renderer.setSize(width, height);
renderer.setClearColor(0x000000, 1);
const scene = new THREE.Scene();
const camera = new THREE.PerspectiveCamera(60, width / height, 0.01, 1000);
// ?spark={...}: SparkRenderer options to try (maxStdDev, blurAmount, ...); none: its defaults.
const spark = new SparkRenderer({ renderer, ...JSON.parse(params.get('spark') || '{}') });
scene.add(spark);
const mesh = new SplatMesh({ url: '/field.ply' });
mesh.quaternion.set(1, 0, 0, 0);  // OpenCV field axes -> three.js axes
scene.add(mesh);
const gl = renderer.getContext();
const pixel = new Uint8Array(4);
// One frame; finished: a pixel read back waits for the GPU, so the frame counts only once drawn.
function frame(finished = true) {
  renderer.render(scene, camera);
  if (finished) gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, pixel);
}
const nextFrame = () => new Promise((resolve) => requestAnimationFrame(resolve));

window.bench = {
  ready: mesh.initialized.then(async () => { for (let i = 0; i < 3; i++) { await nextFrame(); frame(); } }),
  // The camera from its three.js world matrix (16 numbers, column major) and vertical fov.
  setView(matrix, fov) {
    new THREE.Matrix4().fromArray(matrix).decompose(camera.position, camera.quaternion, new THREE.Vector3());
    camera.fov = fov;
    camera.updateProjectionMatrix();
  },
  // Draws until Spark has sorted for this camera and nothing is pending.
  async settle() {
    let quiet = 0;
    for (let i = 0; i < 400 && quiet < 3; i++) {
      await nextFrame();
      frame();
      quiet = spark.sorting || spark.sortDirty ? 0 : quiet + 1;
    }
  },
  // Frames per second while the camera orbits `target` (three.js coordinates): one per animation
  // frame (the browser paces them by what the GPU finishes), each waited for if `finished`.
  async fps(seconds, target, finished) {
    const centre = new THREE.Vector3(...target), axis = new THREE.Vector3(0, 1, 0);
    const start = performance.now();
    let n = 0;
    while (performance.now() - start < seconds * 1000) {
      camera.position.sub(centre).applyAxisAngle(axis, 0.01).add(centre);
      camera.lookAt(centre);
      await nextFrame();
      frame(finished);
      n++;
    }
    return (n * 1000) / (performance.now() - start);
  },
};
