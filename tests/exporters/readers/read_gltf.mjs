// Reads a GLB with three.js's GLTFLoader and prints, as JSON, every mesh it built: name, vertex
// count, attribute names, the first vertex's colour and feature id, and the node's extras.
// Run from the export tests: node read_gltf.mjs <node_modules> <file.glb>
import { readFileSync } from 'node:fs';
import { pathToFileURL } from 'node:url';

const [modules, file] = process.argv.slice(2);
const bytes = readFileSync(file);
const buffer = bytes.buffer.slice(bytes.byteOffset, bytes.byteOffset + bytes.byteLength);
const { GLTFLoader } = await import(pathToFileURL(`${modules}/three/examples/jsm/loaders/GLTFLoader.js`).href);

const gltf = await new Promise((resolve, reject) => new GLTFLoader().parse(buffer, '', resolve, reject));
const meshes = [];
gltf.scene.traverse((o) => {
  if (!o.isMesh && !o.isPoints) return;
  const g = o.geometry;
  const colour = g.getAttribute('color');
  const id = g.getAttribute('_feature_id_0');
  meshes.push({
    name: o.name,
    points: !!o.isPoints,
    vertices: g.getAttribute('position').count,
    attributes: Object.keys(g.attributes).sort(),
    first_colour: colour ? [colour.getX(0), colour.getY(0), colour.getZ(0)] : null,
    first_id: id ? id.getX(0) : null,
    extras: o.userData,
  });
});
console.log(JSON.stringify({ meshes }));
