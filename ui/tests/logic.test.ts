import { describe, expect, it } from 'vitest';
import type { JobStatus } from '../src/lib/api';
import { JobBook } from '../src/lib/jobs';
import { mergePoint, pointsOf } from '../src/lib/optimise.svelte';
import { PolygonDraft } from '../src/lib/polygon';
import { actionFor, kShortcuts } from '../src/lib/shortcuts';
import { appendHistory, historyRowOf, SimulationModel } from '../src/lib/simulation.svelte';

const key = (k: string, mods: Partial<{ ctrlKey: boolean; shiftKey: boolean; metaKey: boolean; altKey: boolean }> = {}) =>
  ({ key: k, ctrlKey: false, shiftKey: false, metaKey: false, altKey: false, ...mods });

describe('shortcuts', () => {
  it('maps keys to actions, Ctrl+Z to undo and Ctrl+Shift+Z to redo', () => {
    expect(actionFor(key('1'), false)).toBe('menu-import');
    expect(actionFor(key('6'), false)).toBe('menu-optimise');
    expect(actionFor(key('z', { ctrlKey: true }), false)).toBe('undo');
    expect(actionFor(key('Z', { ctrlKey: true, shiftKey: true }), false)).toBe('redo');
    expect(actionFor(key('y', { metaKey: true }), false)).toBe('redo');
    expect(actionFor(key('?', { shiftKey: true }), false)).toBe('help');
    expect(actionFor(key('A'), false)).toBe('tool-landmark');
    expect(actionFor(key(']'), false)).toBe('state-next');
  });
  it('leaves typing alone except Escape and Ctrl+S', () => {
    expect(actionFor(key('a'), true)).toBeNull();
    expect(actionFor(key('z', { ctrlKey: true }), true)).toBeNull();
    expect(actionFor(key('Escape'), true)).toBe('escape');
    expect(actionFor(key('s', { ctrlKey: true }), true)).toBe('save');
  });
  it('lists every action it handles in the overlay', () => {
    const listed = new Set(kShortcuts.map((s) => s.action));
    for (const k of ['a', 'p', 'c', 'f', 'm', 'v', ' ', 'Escape', '?', '[']) expect(listed.has(actionFor(key(k), false)!)).toBe(true);
  });
});

describe('PolygonDraft', () => {
  const w: [number, number, number] = [0, 0, 0];
  it('closes when the first pin is clicked again, with three pins or more', () => {
    const p = new PolygonDraft();
    expect(p.click({ x: 0, y: 0, world: w })).toBe('added');
    expect(p.click({ x: 100, y: 0, world: w })).toBe('added');
    expect(p.click({ x: 3, y: 3, world: w })).toBe('ignored');
    expect(p.click({ x: 100, y: 100, world: w })).toBe('added');
    expect(p.click({ x: 4, y: -4, world: w })).toBe('closed');
    expect(p.closed).toBe(true);
    expect(p.click({ x: 50, y: 50, world: w })).toBe('ignored');
    expect(p.worldPins()).toHaveLength(3);
    p.undo();
    expect(p.closed).toBe(false);
    p.undo();
    expect(p.pins).toHaveLength(2);
  });
});

describe('JobBook', () => {
  const job = (over: Partial<JobStatus>): JobStatus => ({ id: 'job-1', kind: 'import', state: 'running', stage: '', fraction: 0, ...over });
  it('merges events and resolves a waiter when the job ends', async () => {
    const book = new JobBook();
    const done = book.wait('job-1');
    book.update(job({ stage: 'segment', fraction: 0.4, note: '12 components' }));
    expect(book.jobs.get('job-1')?.stage).toBe('segment');
    book.update(job({ stage: 'segment', state: 'done', fraction: 1, result: { cached: true } }));
    await expect(done).resolves.toMatchObject({ state: 'done', result: { cached: true }, note: '12 components' });
    await expect(book.wait('job-1')).resolves.toMatchObject({ state: 'done' });
    expect(book.waiting()).toEqual([]);
  });
  it('prunes old finished jobs but keeps running ones', () => {
    const book = new JobBook();
    for (let i = 0; i < 5; ++i) book.update(job({ id: `job-${i}`, state: 'done' }));
    book.update(job({ id: 'job-9' }));
    book.prune(2);
    expect([...book.jobs.keys()]).toEqual(['job-3', 'job-4', 'job-9']);
  });
});

describe('plots', () => {
  it('appends simulation rows in step order and thins past the cap', () => {
    let rows = appendHistory([], { step: 1, time_s: 0.1, cells: 5, mean_stress: 0, max_stress: 0 });
    rows = appendHistory(rows, { step: 1, time_s: 0.1, cells: 5, mean_stress: 0, max_stress: 0 });
    expect(rows).toHaveLength(1);
    for (let s = 2; s <= 10; ++s) rows = appendHistory(rows, { step: s, time_s: s / 10, cells: s, mean_stress: 0, max_stress: 0 }, 8);
    expect(rows.length).toBeLessThanOrEqual(8);
    expect(rows[rows.length - 1].step).toBe(10);
  });
  it('keeps the status numbers when the server has no simulation ({"status": "none"})', async () => {
    const api = { get: async () => ({ status: 'none' }) } as unknown as ConstructorParameters<typeof SimulationModel>[0];
    const stream = { on: () => {}, onFrame: () => {} } as unknown as ConstructorParameters<typeof SimulationModel>[1];
    const sim = new SimulationModel(api, stream);
    await sim.refresh();
    expect(sim.status.status).toBe('none');
    expect(sim.status.time_s.toFixed(2)).toBe('0.00');
    expect(sim.status.steps_per_s).toBe(0);
  });
  it('finds the history row of a simulation event', () => {
    expect(historyRowOf({ type: 'simulation', last: { step: 3, time_s: 1, cells: 2, mean_stress: 0.1, max_stress: 0.2 } })?.step).toBe(3);
    expect(historyRowOf({ type: 'simulation', step: 4, time_s: 1, cells: 2, mean_stress: 0.1, max_stress: 0.2 })).toBeNull();
    expect(historyRowOf({ type: 'simulation', step: 4 })).toBeNull();
  });
  it('keeps one fitness point per generation in order', () => {
    let pts = pointsOf([{ generation: 0, best_fitness: 0.2, mean_fitness: 0.1 }]);
    pts = mergePoint(pts, { generation: 2, best: 0.5, mean: 0.3 });
    pts = mergePoint(pts, { generation: 1, best: 0.4, mean: 0.2 });
    pts = mergePoint(pts, { generation: 1, best: 0.45, mean: 0.2 });
    expect(pts.map((p) => [p.generation, p.best])).toEqual([[0, 0.2], [1, 0.45], [2, 0.5]]);
  });
});

describe('OptimiseModel.targetPlot', () => {
  it('plots the best genome’s cells per target and the target counts', async () => {
    const { OptimiseModel } = await import('../src/lib/optimise.svelte');
    const m = new OptimiseModel({} as never, { on: () => () => {} } as never);
    m.detail = {
      name: 'r', status: 'done', generations_done: 2,
      experiment: { targets: [{ time_s: 20, cells: 400 }, { time_s: 40 }] },
      generations: [0, 1].map((g) => ({
        generation: g, best_fitness: 1, mean_fitness: 0.5, best: 1,
        genomes: [{ fitness: 0, targets: [{ time_s: 20, cells: 1 }, { time_s: 40, cells: 2 }] }, { fitness: 1, targets: [{ time_s: 20, cells: 100 + g }, { time_s: 40, cells: 200 + g }] }],
      })),
    };
    const p = m.targetPlot();
    expect(p.series.map((s) => s.label)).toEqual(['cells at 20 s', 'target at 20 s', 'cells at 40 s']);
    expect(p.data).toEqual([[0, 1], [100, 101], [400, 400], [200, 201]]);
  });
});

describe('render timing flag', () => {
  it('is on only for perf=1 in the page query', async () => {
    const { measureRequested } = await import('../src/lib/scene3d');
    expect(measureRequested('?token=abc&perf=1')).toBe(true);
    expect(measureRequested('?perf=1')).toBe(true);
    expect(measureRequested('?token=abc')).toBe(false);
    expect(measureRequested('?token=abc&perf=0')).toBe(false);
    expect(measureRequested('')).toBe(false);
  });
});
