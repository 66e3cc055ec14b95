// A 3DGS PLY (the chunks `ccgs view` serves) as PlayCanvas's GSplatData: one column per vertex
// property, read on the page's thread. A chunk holds at most 65,536 Gaussians, so this takes a few
// milliseconds per chunk; reading it here rather than through the engine's asset loader lets the
// page draw each chunk as it arrives and keep its labels beside it.
import { GSplatData } from 'playcanvas';

const READERS = {
  char: ['getInt8', 1], int8: ['getInt8', 1], uchar: ['getUint8', 1], uint8: ['getUint8', 1],
  short: ['getInt16', 2], int16: ['getInt16', 2], ushort: ['getUint16', 2], uint16: ['getUint16', 2],
  int: ['getInt32', 4], int32: ['getInt32', 4], uint: ['getUint32', 4], uint32: ['getUint32', 4],
  float: ['getFloat32', 4], float32: ['getFloat32', 4], double: ['getFloat64', 8], float64: ['getFloat64', 8],
};
const NEEDED = ['x', 'y', 'z', 'f_dc_0', 'f_dc_1', 'f_dc_2', 'opacity', 'scale_0', 'scale_1', 'scale_2',
  'rot_0', 'rot_1', 'rot_2', 'rot_3'];

// {count, stride, properties: [{name, type, offset}], body: byte offset of the vertex data}
function readHeader(bytes) {
  const text = new TextDecoder().decode(new Uint8Array(bytes, 0, Math.min(bytes.byteLength, 65536)));
  const end = text.indexOf('end_header\n');
  if (!text.startsWith('ply\n') || end < 0) throw new Error('not a PLY file');
  let count = -1, stride = 0, inVertex = false;
  const properties = [];
  for (const line of text.slice(0, end).split('\n')) {
    const words = line.trim().split(/\s+/);
    if (words[0] === 'format' && words[1] !== 'binary_little_endian') throw new Error(`PLY format ${words[1]} is not read here`);
    if (words[0] === 'element') {
      inVertex = words[1] === 'vertex';
      if (inVertex) count = Number(words[2]);
      else if (count >= 0) break;  // the vertex element comes first; what follows is not read
    } else if (words[0] === 'property' && inVertex) {
      if (!(words[1] in READERS)) throw new Error(`PLY property type ${words[1]} is not read here`);
      properties.push({ name: words[2], type: words[1], offset: stride });
      stride += READERS[words[1]][1];
    }
  }
  if (count < 0) throw new Error('PLY has no vertex element');
  const body = new TextEncoder().encode(text.slice(0, end + 'end_header\n'.length)).length;
  if (body + count * stride > bytes.byteLength) throw new Error(`PLY holds ${bytes.byteLength} bytes, its header declares ${body + count * stride}`);
  return { count, stride, properties, body };
}

// The Gaussians' properties as float columns (PlayCanvas reads x, y, z, rot_*, scale_*, opacity,
// f_dc_* and f_rest_* by name; a degree-3 field has f_rest_0..44).
export function readPly(bytes) {
  const { count, stride, properties, body } = readHeader(bytes);
  const names = new Set(properties.map((p) => p.name));
  for (const name of NEEDED) if (!names.has(name)) throw new Error(`PLY lacks property ${name}`);
  const view = new DataView(bytes, body);
  // A field of floats only (what ccgs writes) is read through one aligned copy of its rows.
  const floats = properties.every((p) => READERS[p.type][0] === 'getFloat32')
    ? new Float32Array(bytes.slice(body, body + count * stride)) : null;
  const columns = properties.filter((p) => NEEDED.includes(p.name) || p.name.startsWith('f_rest_')).map((p) => {
    const storage = new Float32Array(count);
    if (floats) {
      const step = stride / 4;
      for (let i = 0, at = p.offset / 4; i < count; i++, at += step) storage[i] = floats[at];
    } else {
      const [getter] = READERS[p.type];
      for (let i = 0, at = p.offset; i < count; i++, at += stride) storage[i] = view[getter](at, true);
    }
    return { type: 'float', name: p.name, storage, byteSize: 4 };
  });
  return new GSplatData([{ name: 'vertex', count, properties: columns }]);
}
