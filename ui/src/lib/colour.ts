// Colour maps of the 3D view and the plots. Every map writes linear RGB in [0, 1] into a
// Float32Array at an offset, so the per-frame loops allocate nothing.

import type { Frame } from './binary';

export type Rgb = [number, number, number];

export type ColourMode = 'type' | 'stress' | 'field';

function clamp01(x: number): number {
  return Number.isFinite(x) ? Math.min(1, Math.max(0, x)) : 0;
}

/** Grey value → grey ramp (dark grey to white, so the lowest voxels stay visible on black). */
export function greyColour(grey: number, min: number, max: number, out: Float32Array, at: number): void {
  const t = max > min ? clamp01((grey - min) / (max - min)) : 1;
  const v = 0.25 + 0.75 * t;
  out[at] = v;
  out[at + 1] = v;
  out[at + 2] = v;
}

/** Stress → white (no stress) to red (at `max` and above), as the paper's Fig. 3. */
export function stressColour(stress: number, max: number, out: Float32Array, at: number): void {
  const t = max > 0 ? clamp01(stress / max) : 0;
  out[at] = 1;
  out[at + 1] = 1 - t;
  out[at + 2] = 1 - t;
}

// Viridis at five stops: a perceptually even map for a morphogen field.
const kViridis: Rgb[] = [
  [0.267, 0.005, 0.329], [0.229, 0.322, 0.546], [0.128, 0.567, 0.551], [0.369, 0.789, 0.383], [0.993, 0.906, 0.144],
];

/** Field value in [min, max] → viridis. */
export function fieldColour(value: number, min: number, max: number, out: Float32Array, at: number): void {
  const t = max > min ? clamp01((value - min) / (max - min)) : 0;
  const x = t * (kViridis.length - 1);
  const i = Math.min(kViridis.length - 2, Math.floor(x));
  const f = x - i;
  for (let k = 0; k < 3; ++k) out[at + k] = kViridis[i][k] * (1 - f) + kViridis[i + 1][k] * f;
}

// Cell types by their index in the state's cell-type list: purple and green first, as the
// paper's Fig. 7, then well-separated hues.
export const kTypePalette: Rgb[] = [
  [0.58, 0.35, 0.85], [0.3, 0.8, 0.35], [0.95, 0.6, 0.15], [0.2, 0.6, 0.95],
  [0.95, 0.3, 0.45], [0.9, 0.85, 0.25], [0.3, 0.85, 0.85], [0.75, 0.75, 0.75],
];

export function typeColour(index: number): Rgb {
  const n = kTypePalette.length;
  return kTypePalette[((index % n) + n) % n];
}

export function typeCss(index: number): string {
  const [r, g, b] = typeColour(index);
  return `rgb(${Math.round(r * 255)}, ${Math.round(g * 255)}, ${Math.round(b * 255)})`;
}

/** The colour of the selection highlight. */
export const kSelectionColour: Rgb = [1.0, 0.78, 0.1];

/** Per-particle colours of a frame by type, stress (white → red) or field (viridis); the
 *  stress and field scales are the frame's own range. */
export function colourFrame(frame: Frame, mode: ColourMode, out: Float32Array): void {
  let max = 0;
  let min = Infinity;
  const values = mode === 'field' ? frame.field : frame.stress;
  for (let c = 0; c < frame.cells; ++c) {
    max = Math.max(max, values[c]);
    min = Math.min(min, values[c]);
  }
  const tmp = new Float32Array(3);
  for (let c = 0; c < frame.cells; ++c) {
    if (mode === 'type') tmp.set(typeColour(frame.typeIndex[c]));
    else if (mode === 'stress') stressColour(frame.stress[c], max, tmp, 0);
    else fieldColour(frame.field[c], min, max, tmp, 0);
    const end = c + 1 < frame.cells ? frame.firstParticle[c + 1] : frame.particles;
    for (let p = frame.firstParticle[c]; p < end; ++p) out.set(tmp, 3 * p);
  }
}
