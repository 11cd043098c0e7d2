import { describe, expect, it } from 'vitest';
import { hullThumbnail } from '../src/lib/thumbnail';

// A flat tetrahedron: wide in x and z, thin in y.
const hull = { vertices: [[0, 0, 0], [10, 0, 0], [0, 1, 20], [10, 1, 20]], triangles: [[0, 1, 2], [1, 2, 3]] };

describe('hullThumbnail', () => {
  it('projects onto the two widest axes, y flipped, with a margin', () => {
    const t = hullThumbnail(hull, undefined)!;
    expect(t.axes).toEqual([0, 2]);
    expect(t.viewBox).toBe('-1.0 -21.0 12.0 22.0');
    // Both triangles come out turning the same way in the picture (positive in SVG's y-down frame).
    expect(t.phenotype).toBe('M0.0 0.0L0.0 -20.0L10.0 0.0ZM10.0 0.0L0.0 -20.0L10.0 -20.0Z');
    expect(t.target).toBe('');
  });
  it('reads flat arrays and spans both hulls', () => {
    const flat = { vertices: [0, 0, 0, 40, 0, 0, 0, 0, 40], triangles: [0, 1, 2] };
    const t = hullThumbnail(hull, flat)!;
    expect(t.target).toBe('M0.0 0.0L0.0 -40.0L40.0 0.0Z');
    expect(t.viewBox).toBe('-2.0 -42.0 44.0 44.0');
  });
  it('is null without vertices, and skips triangles with unknown vertices or seen edge-on', () => {
    expect(hullThumbnail(undefined, { vertices: [], triangles: [] })).toBeNull();
    expect(hullThumbnail({ vertices: [[0, 0, 0], [1, 0, 0], [0, 0, 1]], triangles: [[0, 1, 7]] }, undefined)!.phenotype).toBe('');
    const edgeOn = { vertices: [[0, 0, 0], [4, 0, 0], [8, 0, 0], [0, 0, 9]], triangles: [[0, 1, 2]] };
    expect(hullThumbnail(edgeOn, undefined)!.phenotype).toBe('');
  });
});
