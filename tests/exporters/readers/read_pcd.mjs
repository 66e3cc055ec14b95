// Reads a PCD file with three.js's PCDLoader and with loaders.gl's PCDLoader and prints, as JSON,
// what each found: point count, first position, colours (three.js: the first point's, 0..1;
// loaders.gl: the first raw values of COLOR_0) and the labels three.js exposes. Run from the export tests: node read_pcd.mjs <node_modules> <file.pcd>
import { readFileSync } from 'node:fs';
import { pathToFileURL } from 'node:url';

const [modules, file] = process.argv.slice(2);
const bytes = readFileSync(file);
const buffer = bytes.buffer.slice(bytes.byteOffset, bytes.byteOffset + bytes.byteLength);
// The ES module entry of a package (or a file in it) under `modules`.
const load = (name) => {
  if (name.endsWith('.js')) return import(pathToFileURL(`${modules}/${name}`).href);
  const manifest = JSON.parse(readFileSync(`${modules}/${name}/package.json`, 'utf8'));
  let entry = manifest.exports?.['.']?.import ?? manifest.module ?? manifest.main;
  if (typeof entry === 'object') entry = entry.default;
  return import(pathToFileURL(`${modules}/${name}/${entry}`).href);
};

const out = {};
{
  const { PCDLoader } = await load('three/examples/jsm/loaders/PCDLoader.js');
  const points = new PCDLoader().parse(buffer);
  const g = points.geometry;
  const colour = g.getAttribute('color');
  const label = g.getAttribute('label');
  out.three = {
    count: g.getAttribute('position').count,
    colours: !!colour,
    first_colour: colour ? [colour.getX(0), colour.getY(0), colour.getZ(0)] : null,
    labels: label ? Array.from(label.array) : null,
  };
}
{
  const { parse } = await load('@loaders.gl/core');
  const { PCDLoader } = await load('@loaders.gl/pcd');
  const data = await parse(buffer, PCDLoader);
  const colour = data.attributes.COLOR_0;
  out.loaders_gl = {
    count: data.header.vertexCount,
    first_position: Array.from(data.attributes.POSITION.value.slice(0, 3)),
    colours: !!colour,
    colour_values: colour ? Array.from(colour.value.slice(0, 3)) : null,  // raw bytes
  };
}
console.log(JSON.stringify(out));
