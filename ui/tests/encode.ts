// Test-side encoders of the binary formats, written from the documented layouts (not from the
// decoders), so a decoder that drifts from the protocol fails.

export class Writer {
  private bytes: number[] = [];
  private dv = new DataView(new ArrayBuffer(8));
  magic(m: string) { for (const c of m) this.bytes.push(c.charCodeAt(0)); return this; }
  u32(v: number) { this.dv.setUint32(0, v, true); this.push(4); return this; }
  u16(v: number) { this.dv.setUint16(0, v, true); this.push(2); return this; }
  f32(v: number) { this.dv.setFloat32(0, v, true); this.push(4); return this; }
  u8(v: number) { this.bytes.push(v & 0xff); return this; }
  pad4() { while (this.bytes.length % 4) this.bytes.push(0); return this; }
  private push(n: number) { for (let i = 0; i < n; ++i) this.bytes.push(this.dv.getUint8(i)); }
  get length() { return this.bytes.length; }
  buffer(): ArrayBuffer { return new Uint8Array(this.bytes).buffer; }
}

export function cloud(points: { p: [number, number, number]; grey: number; voxel: number }[], total: number, stride: number): ArrayBuffer {
  const w = new Writer().magic('BCLD').u32(1).u32(points.length).u32(total).f32(10).f32(200).u32(stride).u32(0);
  for (const x of points) x.p.forEach((v) => w.f32(v));
  for (const x of points) w.f32(x.grey);
  for (const x of points) w.u32(x.voxel);
  return w.buffer();
}

export interface FrameSpec {
  step: number; timeS: number; positions: number[]; cells: { first: number; type: number; stress: number; field: number }[];
  quantised?: { origin: [number, number, number]; scale: [number, number, number]; q: number[] };
  field?: boolean;
}

export function frame(f: FrameSpec): ArrayBuffer {
  const particles = f.quantised ? f.quantised.q.length / 3 : f.positions.length / 3;
  const w = new Writer().magic('BFRM').u32(1).u32(f.quantised ? 1 : 0).u32(f.step).f32(f.timeS)
    .u32(f.cells.length).u32(particles).u32(f.field ? 1 : 0);
  (f.quantised?.origin ?? [0, 0, 0]).forEach((v) => w.f32(v));
  (f.quantised?.scale ?? [1, 1, 1]).forEach((v) => w.f32(v));
  const positionBytes = f.quantised ? Math.ceil((particles * 6) / 4) * 4 : particles * 12;
  w.u32(positionBytes).u32(0);
  if (f.quantised) {
    f.quantised.q.forEach((v) => w.u16(v));
    w.pad4();
  } else {
    f.positions.forEach((v) => w.f32(v));
  }
  // Column by column (docs/protocol.md "The frame format").
  for (const c of f.cells) w.u32(c.first);
  for (const c of f.cells) w.u32(c.type);
  for (const c of f.cells) w.f32(c.stress);
  for (const c of f.cells) w.f32(c.field);
  return w.buffer();
}
