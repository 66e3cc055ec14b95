// Reads a splat file (SPZ, SOG, PLY …) with Spark's own decoder (its Rust/WebAssembly core, the
// one its SplatMesh uses) and prints, as JSON, the file type Spark detected, the Gaussian count
// and the first Gaussian's position as Spark holds it. Spark has no Node entry point for its
// decoded splats other than transcodeSpz, so the file is transcoded to SPZ version 3 (gzip) and
// that header and first position are read back.
// Run from the export tests: node read_spark.mjs <node_modules> <file>
import { readFileSync } from 'node:fs';
import { pathToFileURL } from 'node:url';
import { gunzipSync } from 'node:zlib';

const [modules, file] = process.argv.slice(2);
const spark = await import(pathToFileURL(`${modules}/@sparkjsdev/spark/dist/spark.module.js`).href);
const bytes = new Uint8Array(readFileSync(file));
const transcoded = await spark.transcodeSpz({ inputs: [{ fileBytes: bytes, pathOrUrl: file }], maxSh: 3, version: 3 });
const raw = gunzipSync(transcoded.fileBytes);
const header = new DataView(raw.buffer, raw.byteOffset, raw.byteLength);
const fractionalBits = raw[13];
const first = [];
for (let a = 0; a < 3; ++a) {
  let v = raw[16 + a * 3] | (raw[17 + a * 3] << 8) | (raw[18 + a * 3] << 16);
  if (v & 0x800000) v |= ~0xffffff;
  first.push(v / (1 << fractionalBits));
}
console.log(JSON.stringify({ type: spark.getSplatFileType(bytes), count: header.getUint32(8, true), first_position: first }));
