import { describe, expect, it } from 'vitest';
import type { Frame } from '../src/lib/binary';
import { colourFrame, fieldColour, greyColour, kTypePalette, stressColour, typeColour, typeCss } from '../src/lib/colour';

const at = (f: (out: Float32Array, i: number) => void) => { const o = new Float32Array(3); f(o, 0); return Array.from(o).map((v) => Math.round(v * 1000) / 1000); };

describe('colour maps', () => {
  it('stress goes from white at 0 to red at the maximum and clamps', () => {
    expect(at((o, i) => stressColour(0, 2, o, i))).toEqual([1, 1, 1]);
    expect(at((o, i) => stressColour(1, 2, o, i))).toEqual([1, 0.5, 0.5]);
    expect(at((o, i) => stressColour(2, 2, o, i))).toEqual([1, 0, 0]);
    expect(at((o, i) => stressColour(9, 2, o, i))).toEqual([1, 0, 0]);
    expect(at((o, i) => stressColour(NaN, 2, o, i))).toEqual([1, 1, 1]);
    expect(at((o, i) => stressColour(1, 0, o, i))).toEqual([1, 1, 1]);
  });

  it('grey is a monotone ramp that keeps the darkest voxels visible', () => {
    expect(at((o, i) => greyColour(0, 0, 100, o, i))).toEqual([0.25, 0.25, 0.25]);
    expect(at((o, i) => greyColour(100, 0, 100, o, i))).toEqual([1, 1, 1]);
    expect(at((o, i) => greyColour(50, 0, 100, o, i))[0]).toBeCloseTo(0.625);
    expect(at((o, i) => greyColour(5, 5, 5, o, i))).toEqual([1, 1, 1]);
  });

  it('field runs through viridis from purple to yellow', () => {
    expect(at((o, i) => fieldColour(0, 0, 1, o, i))).toEqual([0.267, 0.005, 0.329]);
    expect(at((o, i) => fieldColour(1, 0, 1, o, i))).toEqual([0.993, 0.906, 0.144]);
    const mid = at((o, i) => fieldColour(0.5, 0, 1, o, i));
    expect(mid).toEqual([0.128, 0.567, 0.551]);
  });

  it('types take the palette in order (purple and green first, as Fig. 7) and wrap', () => {
    expect(typeColour(0)).toBe(kTypePalette[0]);
    expect(typeColour(kTypePalette.length + 1)).toBe(kTypePalette[1]);
    expect(typeColour(-1)).toBe(kTypePalette[kTypePalette.length - 1]);
    expect(typeCss(1)).toBe('rgb(77, 204, 89)');
  });
});

describe('colourFrame', () => {
  const frame: Frame = {
    step: 0, timeS: 0, cells: 2, particles: 3, quantised: false, hasField: true,
    positions: new Float32Array(9), firstParticle: new Uint32Array([0, 2]), typeIndex: new Uint32Array([0, 1]),
    stress: new Float32Array([0, 4]), field: new Float32Array([1, 3]),
  };
  it('gives every particle its cell colour', () => {
    const out = new Float32Array(9);
    colourFrame(frame, 'type', out);
    expect(Array.from(out.slice(0, 3))).toEqual(Array.from(new Float32Array(kTypePalette[0])));
    expect(Array.from(out.slice(3, 6))).toEqual(Array.from(new Float32Array(kTypePalette[0])));
    expect(Array.from(out.slice(6, 9))).toEqual(Array.from(new Float32Array(kTypePalette[1])));
    colourFrame(frame, 'stress', out);
    expect(Array.from(out)).toEqual([1, 1, 1, 1, 1, 1, 1, 0, 0]);
  });
});
