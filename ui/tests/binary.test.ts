import { describe, expect, it } from 'vitest';
import { BinaryFormatError, decodeCloud, decodeFrame, decodeImage, decodeMesh, framePositionBytes, particleCells } from '../src/lib/binary';
import { Writer, cloud, frame } from './encode';

describe('BCLD', () => {
  it('decodes the header, positions, grey values and voxel indices', () => {
    const c = decodeCloud(cloud([{ p: [1, 2, 3], grey: 50, voxel: 0 }, { p: [-4, 5.5, 6], grey: 150, voxel: 7 }], 14, 7));
    expect(c.count).toBe(2);
    expect(c.total).toBe(14);
    expect(c.stride).toBe(7);
    expect([c.greyMin, c.greyMax]).toEqual([10, 200]);
    expect(Array.from(c.positions)).toEqual([1, 2, 3, -4, 5.5, 6]);
    expect(Array.from(c.grey)).toEqual([50, 150]);
    expect(Array.from(c.voxels)).toEqual([0, 7]);
  });

  it('decodes from an unaligned view too', () => {
    const bytes = new Uint8Array(cloud([{ p: [1, 2, 3], grey: 9, voxel: 4 }], 1, 1));
    const shifted = new Uint8Array(bytes.length + 1);
    shifted.set(bytes, 1);
    const c = decodeCloud(shifted.subarray(1));
    expect(Array.from(c.positions)).toEqual([1, 2, 3]);
    expect(Array.from(c.voxels)).toEqual([4]);
  });

  it('names a truncated download, a wrong magic and a wrong version', () => {
    const b = cloud([{ p: [1, 2, 3], grey: 9, voxel: 4 }], 1, 1);
    expect(() => decodeCloud(b.slice(0, b.byteLength - 4))).toThrow(/BCLD: 48 bytes, expected 52/);
    expect(() => decodeCloud(new Writer().magic('BMSH').u32(1).u32(0).u32(0).u32(0).u32(0).u32(0).u32(0).buffer())).toThrow(/magic is "BMSH"/);
    expect(() => decodeCloud(new Writer().magic('BCLD').u32(2).u32(0).u32(0).u32(0).u32(0).u32(0).u32(0).buffer())).toThrow(BinaryFormatError);
  });
});

describe('BMSH', () => {
  it('decodes vertices and triangles', () => {
    const w = new Writer().magic('BMSH').u32(1).u32(3).u32(1);
    [0, 0, 0, 1, 0, 0, 0, 1, 0].forEach((v) => w.f32(v));
    [0, 1, 2].forEach((v) => w.u32(v));
    const m = decodeMesh(w.buffer());
    expect(Array.from(m.positions)).toEqual([0, 0, 0, 1, 0, 0, 0, 1, 0]);
    expect(Array.from(m.indices)).toEqual([0, 1, 2]);
  });

  it('refuses a vertex index past the vertices', () => {
    const w = new Writer().magic('BMSH').u32(1).u32(1).u32(1).f32(0).f32(0).f32(0).u32(0).u32(0).u32(5);
    expect(() => decodeMesh(w.buffer())).toThrow(/vertex index 5 >= 1/);
  });
});

describe('BIMG', () => {
  it('decodes a width × height grey image row-major', () => {
    const w = new Writer().magic('BIMG').u32(1).u32(3).u32(2);
    [0, 10, 20, 30, 40, 255].forEach((v) => w.u8(v));
    const img = decodeImage(w.buffer());
    expect([img.width, img.height]).toEqual([3, 2]);
    expect(Array.from(img.pixels)).toEqual([0, 10, 20, 30, 40, 255]);
  });

  it('refuses a short image', () => {
    const w = new Writer().magic('BIMG').u32(1).u32(3).u32(2).u8(0);
    expect(() => decodeImage(w.buffer())).toThrow(/expected 22/);
  });
});

describe('BFRM', () => {
  const cells = [
    { first: 0, type: 0, stress: 0.5, field: 1 },
    { first: 2, type: 1, stress: 2, field: 3 },
  ];

  it('decodes float positions and the per-cell columns', () => {
    const f = decodeFrame(frame({ step: 42, timeS: 1.5, positions: [0, 1, 2, 3, 4, 5, 6, 7, 8], cells, field: true }));
    expect([f.step, f.timeS, f.cells, f.particles, f.quantised, f.hasField]).toEqual([42, 1.5, 2, 3, false, true]);
    expect(Array.from(f.positions)).toEqual([0, 1, 2, 3, 4, 5, 6, 7, 8]);
    expect(Array.from(f.firstParticle)).toEqual([0, 2]);
    expect(Array.from(f.typeIndex)).toEqual([0, 1]);
    expect(Array.from(f.stress)).toEqual([0.5, 2]);
    expect(Array.from(f.field)).toEqual([1, 3]);
    expect(Array.from(particleCells(f))).toEqual([0, 0, 1]);
  });

  it('dequantises u16 positions (origin + q * scale), padded to 4 bytes', () => {
    expect(framePositionBytes(3, true)).toBe(20);
    const f = decodeFrame(frame({
      step: 1, timeS: 0, positions: [], cells,
      quantised: { origin: [10, 20, 30], scale: [0.5, 1, 2], q: [0, 0, 0, 2, 2, 2, 65535, 1, 3] },
    }));
    expect(f.quantised).toBe(true);
    expect(Array.from(f.positions)).toEqual([10, 20, 30, 11, 22, 34, 10 + 65535 * 0.5, 21, 36]);
  });

  it('reads the 64-byte header and refuses a position block count that does not match', () => {
    const b = frame({ step: 7, timeS: 0, positions: [1, 2, 3], cells: [{ first: 0, type: 3, stress: 0, field: 0 }] });
    expect(b.byteLength).toBe(64 + 12 + 16);
    const f = decodeFrame(b);
    expect(f.step).toBe(7);
    expect(Array.from(f.positions)).toEqual([1, 2, 3]);
    expect(Array.from(f.typeIndex)).toEqual([3]);
    new DataView(b).setUint32(56, 16, true);
    expect(() => decodeFrame(b)).toThrow(/position block of 16 bytes/);
  });

  it('refuses a frame too short for its counts and cells out of order', () => {
    const b = frame({ step: 1, timeS: 0, positions: [0, 1, 2, 3, 4, 5, 6, 7, 8], cells });
    expect(() => decodeFrame(b.slice(0, b.byteLength - 8))).toThrow(/expected 132 for 3 particles and 2 cells/);
    const bad = frame({ step: 1, timeS: 0, positions: [0, 1, 2, 3, 4, 5], cells: [{ first: 1, type: 0, stress: 0, field: 0 }, { first: 0, type: 0, stress: 0, field: 0 }] });
    expect(() => decodeFrame(bad)).toThrow(/out of order/);
  });
});

describe('VoxelLookup', () => {
  it('finds voxels in an ascending cloud and in an unordered one', async () => {
    const { VoxelLookup } = await import('../src/lib/binary');
    const sorted = new VoxelLookup(new Uint32Array([0, 7, 14, 21]));
    expect([sorted.indexOf(0), sorted.indexOf(14), sorted.indexOf(21), sorted.indexOf(8)]).toEqual([0, 2, 3, -1]);
    const shuffled = new VoxelLookup(new Uint32Array([14, 0, 21, 7]));
    expect([shuffled.indexOf(0), shuffled.indexOf(7), shuffled.indexOf(3)]).toEqual([1, 3, -1]);
  });
});
