// The optimise gallery's thumbnail of a phenotype: its hull at a target time and the target's
// hull, projected onto the plane of their two widest axes, as SVG paths (one path per hull).
// Projected, a closed surface's front triangles turn one way and its back ones the other, so
// under the non-zero rule they would cancel and nothing would fill: each triangle is turned the
// same way first, and their union fills evenly.

import type { HullJson } from './api';

export interface HullThumbnail {
  /** SVG viewBox "minX minY width height" in projected µm (y flipped: up is up). */
  viewBox: string;
  phenotype: string;
  target: string;
  /** The projection's axes (0 x, 1 y, 2 z), widest first. */
  axes: [number, number];
}

function triples(a: number[][] | number[]): number[][] {
  if (!a.length) return [];
  if (Array.isArray(a[0])) return a as number[][];
  const flat = a as number[];
  const out: number[][] = [];
  for (let i = 0; i + 2 < flat.length; i += 3) out.push([flat[i], flat[i + 1], flat[i + 2]]);
  return out;
}

function path(hull: HullJson | undefined, u: number, v: number): string {
  if (!hull) return '';
  const p = triples(hull.vertices);
  const parts: string[] = [];
  for (const t of triples(hull.triangles)) {
    const [a, b, c] = t.map((i) => p[i]);
    if (!a || !b || !c) continue;
    // The turn of the projected triangle in SVG coordinates (x = q[u], y = -q[v]).
    const turn = (b[u] - a[u]) * (a[v] - c[v]) - (a[v] - b[v]) * (c[u] - a[u]);
    if (turn === 0) continue;  // seen edge-on: nothing to fill
    const xy = (q: number[]) => `${q[u].toFixed(1)} ${(-q[v]).toFixed(1)}`;
    const [second, third] = turn > 0 ? [b, c] : [c, b];
    parts.push(`M${xy(a)}L${xy(second)}L${xy(third)}Z`);
  }
  return parts.join('');
}

/** The thumbnail of `hull` against `target`, or null when neither has a vertex. */
export function hullThumbnail(hull: HullJson | undefined, target: HullJson | undefined): HullThumbnail | null {
  const points = [...triples(hull?.vertices ?? []), ...triples(target?.vertices ?? [])];
  if (!points.length) return null;
  const lo = [Infinity, Infinity, Infinity];
  const hi = [-Infinity, -Infinity, -Infinity];
  for (const q of points)
    for (let k = 0; k < 3; ++k) {
      lo[k] = Math.min(lo[k], q[k]);
      hi[k] = Math.max(hi[k], q[k]);
    }
  const order = [0, 1, 2].sort((a, b) => hi[b] - lo[b] - (hi[a] - lo[a]) || a - b);
  const [u, v] = [Math.min(order[0], order[1]), Math.max(order[0], order[1])];
  const margin = 0.05 * Math.max(hi[u] - lo[u], hi[v] - lo[v], 1);
  const w = hi[u] - lo[u] + 2 * margin;
  const h = hi[v] - lo[v] + 2 * margin;
  return {
    viewBox: `${(lo[u] - margin).toFixed(1)} ${(-hi[v] - margin).toFixed(1)} ${w.toFixed(1)} ${h.toFixed(1)}`,
    phenotype: path(hull, u, v),
    target: path(target, u, v),
    axes: [u, v],
  };
}
