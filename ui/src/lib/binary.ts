// Decoders of the server's little-endian binary downloads (docs/protocol.md, API v1):
// BCLD (voxel cloud), BMSH (tissue mesh), BIMG (thumbnail) and BFRM (simulation frame).
// Every decoder checks the magic, the version and the length, and throws a BinaryFormatError
// naming what is wrong, so a truncated download never turns into garbage on screen.

export class BinaryFormatError extends Error {
  constructor(kind: string, what: string) {
    super(`${kind}: ${what}`);
    this.name = 'BinaryFormatError';
  }
}

export interface Cloud {
  count: number;
  /** Voxels of the state (the cloud holds every stride-th of them). */
  total: number;
  greyMin: number;
  greyMax: number;
  stride: number;
  /** count*3 positions in LPS µm. */
  positions: Float32Array;
  grey: Float32Array;
  /** Index of each point into the state's voxel cloud (what selections and picking name). */
  voxels: Uint32Array;
}

export interface Mesh {
  /** vertices*3 positions in LPS µm. */
  positions: Float32Array;
  /** triangles*3 vertex indices. */
  indices: Uint32Array;
}

export interface GreyImage {
  width: number;
  height: number;
  /** width*height bytes, row-major. */
  pixels: Uint8Array;
}

export interface Frame {
  step: number;
  timeS: number;
  cells: number;
  particles: number;
  quantised: boolean;
  hasField: boolean;
  /** particles*3 positions in µm (dequantised when the frame was quantised). */
  positions: Float32Array;
  /** Per cell: its first particle (a cell's particles are contiguous). */
  firstParticle: Uint32Array;
  typeIndex: Uint32Array;
  stress: Float32Array;
  field: Float32Array;
}

const kLittle = true;

function view(buffer: ArrayBuffer | ArrayBufferView): DataView {
  if (buffer instanceof ArrayBuffer) return new DataView(buffer);
  return new DataView(buffer.buffer, buffer.byteOffset, buffer.byteLength);
}

function checkMagic(dv: DataView, magic: string, headerBytes: number): void {
  if (dv.byteLength < headerBytes)
    throw new BinaryFormatError(magic, `${dv.byteLength} bytes, shorter than the ${headerBytes}-byte header`);
  let got = '';
  for (let i = 0; i < 4; ++i) got += String.fromCharCode(dv.getUint8(i));
  if (got !== magic) throw new BinaryFormatError(magic, `magic is "${got}", expected "${magic}"`);
  const version = dv.getUint32(4, kLittle);
  if (version !== 1) throw new BinaryFormatError(magic, `version ${version}, expected 1`);
}

function checkLength(dv: DataView, magic: string, expected: number): void {
  if (dv.byteLength !== expected)
    throw new BinaryFormatError(magic, `${dv.byteLength} bytes, expected ${expected} from the header`);
}

const kHostLittle = new Uint8Array(new Uint32Array([1]).buffer)[0] === 1;

// Copies (rather than views) keep the arrays aligned whatever the source buffer's offset; an
// aligned run on a little-endian host is one memcpy (a 1 M-voxel cloud decodes in milliseconds).
function canSlice(dv: DataView, offset: number): boolean {
  return kHostLittle && (dv.byteOffset + offset) % 4 === 0;
}

type Column = Float32Array | Uint32Array;

interface ColumnType<T> {
  new (length: number): T;
  new (buffer: ArrayBuffer): T;
}

function column<T extends Column>(dv: DataView, offset: number, n: number, Type: ColumnType<T>, get: (at: number) => number): T {
  const start = dv.byteOffset + offset;
  if (canSlice(dv, offset)) return new Type(dv.buffer.slice(start, start + 4 * n) as ArrayBuffer);
  const out = new Type(n);
  for (let i = 0; i < n; ++i) out[i] = get(offset + 4 * i);
  return out;
}

function f32(dv: DataView, offset: number, n: number): Float32Array {
  return column(dv, offset, n, Float32Array, (at) => dv.getFloat32(at, kLittle));
}

function u32(dv: DataView, offset: number, n: number): Uint32Array {
  return column(dv, offset, n, Uint32Array, (at) => dv.getUint32(at, kLittle));
}

/** BCLD: 32-byte header (magic, version, count, total, grey_min, grey_max, stride, reserved),
 *  then count*3 f32 positions, count f32 grey values, count u32 voxel indices. */
export function decodeCloud(buffer: ArrayBuffer | ArrayBufferView): Cloud {
  const dv = view(buffer);
  checkMagic(dv, 'BCLD', 32);
  const count = dv.getUint32(8, kLittle);
  checkLength(dv, 'BCLD', 32 + count * 20);
  return {
    count,
    total: dv.getUint32(12, kLittle),
    greyMin: dv.getFloat32(16, kLittle),
    greyMax: dv.getFloat32(20, kLittle),
    stride: dv.getUint32(24, kLittle),
    positions: f32(dv, 32, count * 3),
    grey: f32(dv, 32 + count * 12, count),
    voxels: u32(dv, 32 + count * 16, count),
  };
}

/** BMSH: magic, version, vertices, triangles, then vertices*3 f32 and triangles*3 u32. */
export function decodeMesh(buffer: ArrayBuffer | ArrayBufferView): Mesh {
  const dv = view(buffer);
  checkMagic(dv, 'BMSH', 16);
  const vertices = dv.getUint32(8, kLittle);
  const triangles = dv.getUint32(12, kLittle);
  checkLength(dv, 'BMSH', 16 + vertices * 12 + triangles * 12);
  const indices = u32(dv, 16 + vertices * 12, triangles * 3);
  for (const i of indices)
    if (i >= vertices) throw new BinaryFormatError('BMSH', `vertex index ${i} >= ${vertices} vertices`);
  return { positions: f32(dv, 16, vertices * 3), indices };
}

/** BIMG: magic, version, width, height, then width*height u8. */
export function decodeImage(buffer: ArrayBuffer | ArrayBufferView): GreyImage {
  const dv = view(buffer);
  checkMagic(dv, 'BIMG', 16);
  const width = dv.getUint32(8, kLittle);
  const height = dv.getUint32(12, kLittle);
  checkLength(dv, 'BIMG', 16 + width * height);
  const pixels = new Uint8Array(width * height);
  pixels.set(new Uint8Array(dv.buffer, dv.byteOffset + 16, width * height));
  return { width, height, pixels };
}

/** Fields of the BFRM header (docs/protocol.md "The frame format"), byte offsets. */
export const kFrameHeader = {
  flags: 8, step: 12, timeS: 16, cells: 20, particles: 24, fieldCount: 28, origin: 32, scale: 44,
  positionBytes: 56,
  /** The header's length: the positions start here. */
  bytes: 64,
} as const;

export const kFlagQuantised = 1;
const kCellBytes = 16;

/** Positions' bytes: particles*3 f32, or particles*3 u16 padded to a multiple of 4. */
export function framePositionBytes(particles: number, quantised: boolean): number {
  return quantised ? Math.ceil((particles * 6) / 4) * 4 : particles * 12;
}

/** BFRM: the 64-byte header (kFrameHeader), positions (the header's byte count), then per-cell
 *  columns u32 first_particle[C], u32 type[C], f32 stress[C], f32 field[C]. */
export function decodeFrame(buffer: ArrayBuffer | ArrayBufferView): Frame {
  const dv = view(buffer);
  checkMagic(dv, 'BFRM', kFrameHeader.bytes);
  const h = kFrameHeader;
  const flags = dv.getUint32(h.flags, kLittle);
  const cells = dv.getUint32(h.cells, kLittle);
  const particles = dv.getUint32(h.particles, kLittle);
  const quantised = (flags & kFlagQuantised) !== 0;
  const positionBytes = dv.getUint32(h.positionBytes, kLittle);
  if (positionBytes !== framePositionBytes(particles, quantised))
    throw new BinaryFormatError('BFRM', `a position block of ${positionBytes} bytes does not hold ${particles} particles`);
  const want = h.bytes + positionBytes + cells * kCellBytes;
  if (dv.byteLength !== want)
    throw new BinaryFormatError('BFRM', `${dv.byteLength} bytes, expected ${want} for ${particles} particles and ${cells} cells`);
  const headerBytes = h.bytes;
  const origin = f32(dv, h.origin, 3);
  const scale = f32(dv, h.scale, 3);
  const positions = new Float32Array(particles * 3);
  if (quantised) {
    for (let i = 0; i < particles * 3; ++i)
      positions[i] = origin[i % 3] + dv.getUint16(headerBytes + 2 * i, kLittle) * scale[i % 3];
  } else {
    positions.set(f32(dv, headerBytes, particles * 3));
  }
  const firstParticle = new Uint32Array(cells);
  const typeIndex = new Uint32Array(cells);
  const stress = new Float32Array(cells);
  const field = new Float32Array(cells);
  const columns = headerBytes + positionBytes;
  for (let c = 0; c < cells; ++c) {
    firstParticle[c] = dv.getUint32(columns + 4 * c, kLittle);
    typeIndex[c] = dv.getUint32(columns + 4 * (cells + c), kLittle);
    stress[c] = dv.getFloat32(columns + 4 * (2 * cells + c), kLittle);
    field[c] = dv.getFloat32(columns + 4 * (3 * cells + c), kLittle);
    if (firstParticle[c] > particles || (c > 0 && firstParticle[c] < firstParticle[c - 1]))
      throw new BinaryFormatError('BFRM', `cell ${c}'s first particle ${firstParticle[c]} is out of order or past ${particles}`);
  }
  return {
    step: dv.getUint32(h.step, kLittle),
    timeS: dv.getFloat32(h.timeS, kLittle),
    cells, particles, quantised,
    hasField: dv.getUint32(h.fieldCount, kLittle) > 0,
    positions, firstParticle, typeIndex, stress, field,
  };
}

/** The cell that owns each particle, from the frame's contiguous ranges. */
export function particleCells(frame: Frame, out?: Uint32Array): Uint32Array {
  const owner = out && out.length >= frame.particles ? out : new Uint32Array(frame.particles);
  for (let c = 0; c < frame.cells; ++c) {
    const end = c + 1 < frame.cells ? frame.firstParticle[c + 1] : frame.particles;
    owner.fill(c, frame.firstParticle[c], end);
  }
  return owner;
}

/** Finds a voxel's point in a cloud: a binary search when the indices ascend (the server's
 *  every-stride-th order), else a hash map built once. A 1 M-point cloud needs no 1 M-entry map. */
export class VoxelLookup {
  private readonly voxels: Uint32Array;
  private readonly map: Map<number, number> | null;

  constructor(voxels: Uint32Array) {
    this.voxels = voxels;
    let sorted = true;
    for (let i = 1; i < voxels.length && sorted; ++i) sorted = voxels[i] > voxels[i - 1];
    this.map = sorted ? null : new Map(Array.from(voxels, (v, i) => [v, i] as [number, number]));
  }

  /** The point index of `voxel`, or -1 when the (subsampled) cloud does not hold it. */
  indexOf(voxel: number): number {
    if (this.map) return this.map.get(voxel) ?? -1;
    let lo = 0;
    let hi = this.voxels.length - 1;
    while (lo <= hi) {
      const mid = (lo + hi) >> 1;
      const x = this.voxels[mid];
      if (x === voxel) return mid;
      if (x < voxel) lo = mid + 1;
      else hi = mid - 1;
    }
    return -1;
  }
}
