// Spark's PackedSplats from a 3DGS PLY, built on the page's own thread with Spark's public
// encoders. The viewer builds its first chunk this way: handing it to Spark's loader would first
// start a worker and instantiate its WebAssembly there, which on a busy machine's software
// renderer is most of the time to the first splats; a few thousand Gaussians take milliseconds
// here. Later chunks (larger) still go through Spark's worker, which keeps the page responsive.
// The result is what Spark's own PLY decoder gives, word for word but for a rare value that falls
// between two codes and is rounded the other way (the browser test checks it).
import { PackedSplats, utils } from '@sparkjsdev/spark';

const SH_C0 = 0.28209479177387814;
const TEXTURE_WIDTH = 2048;  // Spark keeps splats in rows of this many; buffers are whole rows
const SIZES = { char: 1, uchar: 1, int8: 1, uint8: 1, short: 2, ushort: 2, int16: 2, uint16: 2, int: 4, uint: 4,
  int32: 4, uint32: 4, float: 4, float32: 4, double: 8, float64: 8 };

// {count, stride, offsets: name -> byte offset of a float property, body: byte offset of the data}
function readHeader(bytes) {
  const text = new TextDecoder().decode(new Uint8Array(bytes, 0, Math.min(bytes.byteLength, 65536)));
  const end = text.indexOf('end_header\n');
  if (!text.startsWith('ply\n') || end < 0) throw new Error('not a PLY file');
  let count = -1, stride = 0, inVertex = false;
  const offsets = {};
  for (const line of text.slice(0, end).split('\n')) {
    const words = line.trim().split(/\s+/);
    if (words[0] === 'format' && words[1] !== 'binary_little_endian') throw new Error(`PLY format ${words[1]} is not read here`);
    if (words[0] === 'element') {
      inVertex = words[1] === 'vertex';
      if (inVertex) count = Number(words[2]);
      else if (count >= 0) break;  // the vertex element comes first; what follows is not read
    } else if (words[0] === 'property' && inVertex) {
      if (!(words[1] in SIZES)) throw new Error(`PLY property type ${words[1]} is not read here`);
      if (words[1] === 'float' || words[1] === 'float32') offsets[words[2]] = stride;
      stride += SIZES[words[1]];
    }
  }
  if (count < 0) throw new Error('PLY has no vertex element');
  return { count, stride, offsets, body: new TextEncoder().encode(text.slice(0, end + 'end_header\n'.length)).length };
}

export function packPly(bytes) {
  const { count, stride, offsets, body } = readHeader(bytes);
  const need = ['x', 'y', 'z', 'f_dc_0', 'f_dc_1', 'f_dc_2', 'opacity', 'scale_0', 'scale_1', 'scale_2',
    'rot_0', 'rot_1', 'rot_2', 'rot_3'];
  for (const name of need) if (!(name in offsets)) throw new Error(`PLY lacks float property ${name}`);
  let rest = 0;
  while (`f_rest_${rest}` in offsets) rest++;
  const perChannel = rest / 3;  // 3, 8 or 15 for SH degree 1, 2, 3
  const degree = perChannel >= 15 ? 3 : perChannel >= 8 ? 2 : perChannel >= 3 ? 1 : 0;
  const rows = Math.max(1, Math.ceil(count / TEXTURE_WIDTH)) * TEXTURE_WIDTH;
  const packed = new Uint32Array(rows * 4);
  const sh1 = degree >= 1 ? new Uint32Array(rows * 2) : null;
  const sh2 = degree >= 2 ? new Uint32Array(rows * 4) : null;
  const sh3 = degree >= 3 ? new Uint32Array(rows * 4) : null;
  const view = new DataView(bytes, body);
  const o = Object.fromEntries(need.map((n) => [n, offsets[n]]));
  const restAt = Array.from({ length: rest }, (_, k) => offsets[`f_rest_${k}`]);
  // Band b's coefficients k (within the band) as [k0 r, k0 g, k0 b, k1 r, ...]: the PLY stores
  // each colour channel's coefficients in one run (f_rest_[channel * perChannel + coefficient]).
  const band = (base, first, n) => {
    const out = new Float32Array(n * 3);
    for (let k = 0; k < n; k++) for (let c = 0; c < 3; c++) out[k * 3 + c] = view.getFloat32(base + restAt[c * perChannel + first + k], true);
    return out;
  };
  const encoding = { ...DEFAULT_ENCODING };
  for (let i = 0; i < count; i++) {
    const base = i * stride;
    const f = (name) => view.getFloat32(base + o[name], true);
    let qw = f('rot_0'), qx = f('rot_1'), qy = f('rot_2'), qz = f('rot_3');
    const norm = Math.hypot(qw, qx, qy, qz) || 1;
    qw /= norm; qx /= norm; qy /= norm; qz /= norm;
    utils.setPackedSplat(packed, i, f('x'), f('y'), f('z'), Math.exp(f('scale_0')), Math.exp(f('scale_1')),
      Math.exp(f('scale_2')), qx, qy, qz, qw, 1 / (1 + Math.exp(-f('opacity'))), 0.5 + SH_C0 * f('f_dc_0'),
      0.5 + SH_C0 * f('f_dc_1'), 0.5 + SH_C0 * f('f_dc_2'), encoding);
    if (sh1) utils.encodeSh1Rgb(sh1, i, band(base, 0, 3), encoding);
    if (sh2) utils.encodeSh2Rgb(sh2, i, band(base, 3, 5), encoding);
    if (sh3) utils.encodeSh3Rgb(sh3, i, band(base, 8, 7), encoding);
  }
  const extra = {};
  if (sh1) extra.sh1 = sh1;
  if (sh2) extra.sh2 = sh2;
  if (sh3) extra.sh3 = sh3;
  return new PackedSplats({ packedArray: packed, numSplats: count, extra, splatEncoding: encoding });
}

// Spark's default encoding ranges (DEFAULT_SPLAT_ENCODING, not exported): colours 0..1, log scales
// -12..9, SH bands up to 1 in magnitude.
const DEFAULT_ENCODING = { rgbMin: 0, rgbMax: 1, lnScaleMin: -12, lnScaleMax: 9, sh1Max: 1, sh2Max: 1, sh3Max: 1,
  lodOpacity: false };
