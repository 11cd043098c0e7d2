import { describe, expect, it } from 'vitest';
import { Api } from '../src/lib/api';
import { App } from '../src/lib/app.svelte';
import { Stream } from '../src/lib/stream';
import { cloud } from './encode';

/** A fake server: answers by "METHOD path" and records every request. */
function fakeServer(routes: Record<string, unknown>) {
  const calls: { method: string; path: string; body?: unknown }[] = [];
  const api = new Api(async (input, init) => {
    const method = init?.method ?? 'GET';
    const path = input.split('?')[0];
    calls.push({ method, path, body: init?.body ? JSON.parse(init.body as string) : undefined });
    const answer = routes[`${method} ${path}`];
    if (answer === undefined) return new Response(JSON.stringify({ error: { code: 'not_found', message: `no route ${method} ${path}` } }), { status: 404 });
    if (answer instanceof ArrayBuffer) return new Response(answer, { status: 200 });
    return new Response(JSON.stringify(answer), { status: 200 });
  });
  return { api, calls };
}

const noSocket = () => ({ binaryType: '', onopen: null, onclose: null, onerror: null, onmessage: null, close() {} });

describe('App', () => {
  it('restores the saved state and menu on start, and edits landmarks with undo', async () => {
    const S = '/api/v1/states/chick/1';
    const set = (n: number) => ({ name: 'landmarks', landmarks: Array.from({ length: n }, (_, i) => ({ id: i + 1, label: `L${i + 1}`, points_um: [[i, 0, 0]], visible: true })) });
    const { api, calls } = fakeServer({
      'GET /api/v1/session': { menu: 'cells', state: { series: 'chick', index: 1 }, landmarkSet: 'landmarks' },
      'GET /api/v1/project': { project: '/p', catalogue: { project: { name: 'p', path: '/p' }, series: [{ name: 'chick', states: [{ index: 0, time_h: 0, label: '' }, { index: 1, time_h: 12, label: '' }] }] } },
      'GET /api/v1/simulation': { status: 'none', step: 0, time_s: 0, cells: 0, particles: 0, steps_per_s: 0, history: [] },
      'GET /api/v1/runs': [],
      [`GET ${S}`]: { series: 'chick', index: 1 },
      [`GET ${S}/cloud`]: cloud([{ p: [0, 0, 0], grey: 20, voxel: 0 }, { p: [1, 0, 0], grey: 90, voxel: 3 }], 4, 2),
      [`GET ${S}/landmarks`]: [{ name: 'landmarks', landmarks: 1, undo_depth: 0, redo_depth: 0 }],
      [`GET ${S}/landmarks/landmarks`]: set(1),
      [`GET ${S}/cell-types`]: [{ name: 'a', radius_um: 8, particles: 8 }],
      [`GET ${S}/cells`]: [],
      [`POST ${S}/landmarks/landmarks/edit`]: { set: set(2), undo_depth: 1, redo_depth: 0 },
      [`POST ${S}/landmarks/landmarks/undo`]: { set: set(1), undo_depth: 0, redo_depth: 1 },
      'PUT /api/v1/session': {},
    });
    const app = new App(api, new Stream('ws://x', noSocket));
    await app.start();
    expect(app.menu).toBe('cells');
    expect(app.state).toEqual({ series: 'chick', index: 1 });
    expect(app.cloudInfo).toEqual({ count: 2, total: 4, stride: 2 });
    expect(app.greyRange).toEqual([10, 200]);
    expect(app.landmarks.map((l) => l.label)).toEqual(['L1']);
    expect(app.toasts).toEqual([]);

    await app.editLandmark({ op: 'add', label: app.nextLandmarkLabel(), position_um: [5, 5, 5] });
    expect(calls.find((c) => c.path.endsWith('/edit'))?.body).toEqual({ op: 'add', label: 'L2', position_um: [5, 5, 5] });
    expect([app.landmarks.length, app.undoDepth]).toEqual([2, 1]);
    await app.undo();
    expect([app.landmarks.length, app.undoDepth, app.redoDepth]).toEqual([1, 0, 1]);
    await app.undo(); // nothing left to undo: no request
    expect(calls.filter((c) => c.path.endsWith('/undo'))).toHaveLength(1);
    app.stream.close();
  });

  it('shows a server error as a toast with where and expected', async () => {
    const { api } = fakeServer({});
    const app = new App(api, new Stream('ws://x', noSocket));
    await app.attempt(() => Promise.reject(new (class extends Error {})('plain')));
    const r = await app.attempt(() => api.post('/api/v1/import', {}));
    expect(r).toBeUndefined();
    expect(app.toasts.map((t) => [t.kind, t.text])).toEqual([['error', 'plain'], ['error', 'no route POST /api/v1/import']]);
  });
});
