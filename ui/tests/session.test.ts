import { describe, expect, it, vi } from 'vitest';
import { DebouncedSaver, parseSession, type TimerApi, type UiSession } from '../src/lib/session';

function manualTimers() {
  let pending: { fn: () => void; id: number } | null = null;
  let id = 0;
  const api: TimerApi = {
    setTimeout: (fn) => { pending = { fn, id: ++id }; return id; },
    clearTimeout: (h) => { if (pending?.id === h) pending = null; },
  };
  return { api, fire: () => { const p = pending; pending = null; p?.fn(); }, get armed() { return pending !== null; } };
}

describe('DebouncedSaver', () => {
  it('merges changes made within the delay into one save', async () => {
    const t = manualTimers();
    const saved: UiSession[] = [];
    const saver = new DebouncedSaver(async (s) => { saved.push(s); }, 800, t.api);
    saver.restore({ menu: 'import', state: { series: 's', index: 0 } });
    saver.change({ menu: 'cells' });
    saver.change({ camera: { position: [1, 2, 3], target: [0, 0, 0] } });
    saver.change({ menu: 'landmarks' });
    expect(saved).toHaveLength(0);
    t.fire();
    await Promise.resolve();
    expect(saved).toEqual([{ menu: 'landmarks', state: { series: 's', index: 0 }, camera: { position: [1, 2, 3], target: [0, 0, 0] } }]);
    expect(t.armed).toBe(false);
  });

  it('flush saves at once, and does nothing without changes', async () => {
    const t = manualTimers();
    const save = vi.fn(async () => {});
    const saver = new DebouncedSaver(save, 800, t.api);
    await saver.flush();
    expect(save).not.toHaveBeenCalled();
    saver.change({ threshold: 5 });
    await saver.flush();
    expect(save).toHaveBeenCalledTimes(1);
    expect(t.armed).toBe(false);
  });

  it('keeps a failed save pending and reports it', async () => {
    const t = manualTimers();
    const errors: unknown[] = [];
    let fail = true;
    const saved: UiSession[] = [];
    const saver = new DebouncedSaver(async (s) => { if (fail) throw new Error('down'); saved.push(s); }, 800, t.api, (e) => errors.push(e));
    saver.change({ menu: 'save' });
    await saver.flush();
    expect(errors).toHaveLength(1);
    fail = false;
    saver.change({ threshold: 3 });
    await saver.flush();
    expect(saved).toEqual([{ menu: 'save', threshold: 3 }]);
  });
});

describe('parseSession', () => {
  it('keeps the well-formed fields and drops the rest', () => {
    expect(parseSession({ state: { series: 'a', index: 2 }, menu: 'cells', camera: { position: [1, 2, 3], target: [0, 0, 'x'] }, threshold: 4, run: 7 }))
      .toEqual({ state: { series: 'a', index: 2 }, menu: 'cells', threshold: 4 });
    expect(parseSession(null)).toEqual({});
    expect(parseSession('text')).toEqual({});
  });
});
