// The UI's session (GET/PUT /api/v1/session): what a reload restores. Changes are PUT after a
// quiet period, so an orbit drag is one request, not a hundred.

import type { StateRef } from './api';

export interface CameraPose {
  position: [number, number, number];
  target: [number, number, number];
}

export interface UiSession {
  state?: StateRef | null;
  menu?: string;
  camera?: CameraPose | null;
  landmarkSet?: string;
  threshold?: number;
  colourMode?: string;
  run?: string;
}

/** Reads what a stored session holds, dropping what is malformed (a hand-edited file). */
export function parseSession(json: unknown): UiSession {
  if (!json || typeof json !== 'object') return {};
  const j = json as Record<string, unknown>;
  const out: UiSession = {};
  const st = j.state as Record<string, unknown> | undefined;
  if (st && typeof st.series === 'string' && typeof st.index === 'number')
    out.state = { series: st.series, index: st.index };
  if (typeof j.menu === 'string') out.menu = j.menu;
  const cam = j.camera as Record<string, unknown> | undefined;
  const vec = (v: unknown): v is [number, number, number] =>
    Array.isArray(v) && v.length === 3 && v.every((x) => typeof x === 'number' && Number.isFinite(x));
  if (cam && vec(cam.position) && vec(cam.target)) out.camera = { position: cam.position, target: cam.target };
  for (const k of ['landmarkSet', 'colourMode', 'run'] as const) if (typeof j[k] === 'string') out[k] = j[k] as string;
  if (typeof j.threshold === 'number') out.threshold = j.threshold;
  return out;
}

export interface TimerApi {
  setTimeout(fn: () => void, ms: number): unknown;
  clearTimeout(handle: unknown): void;
}

/** Collects changes and calls `save` with the merged session once `delayMs` has passed without
 *  a change. `flush` saves at once (the Save button, page hide). A failed save is reported and the
 *  changes stay pending for the next one. */
export class DebouncedSaver {
  private pending: UiSession = {};
  private dirty = false;
  private timer: unknown = null;
  private current: UiSession = {};
  private readonly save: (session: UiSession) => Promise<unknown>;
  private readonly delayMs: number;
  private readonly timers: TimerApi;
  private readonly onError: (e: unknown) => void;

  constructor(save: (session: UiSession) => Promise<unknown>, delayMs = 800,
              timers: TimerApi = { setTimeout: (f, ms) => globalThis.setTimeout(f, ms), clearTimeout: (h) => globalThis.clearTimeout(h as ReturnType<typeof setTimeout>) },
              onError: (e: unknown) => void = () => {}) {
    this.save = save;
    this.delayMs = delayMs;
    this.timers = timers;
    this.onError = onError;
  }

  /** The session as last restored or changed. */
  get session(): UiSession {
    return { ...this.current, ...this.pending };
  }

  /** Starts from a restored session without saving it back. */
  restore(session: UiSession): void {
    this.current = { ...session };
  }

  change(patch: Partial<UiSession>): void {
    this.pending = { ...this.pending, ...patch };
    this.dirty = true;
    if (this.timer !== null) this.timers.clearTimeout(this.timer);
    this.timer = this.timers.setTimeout(() => {
      this.timer = null;
      void this.flush();
    }, this.delayMs);
  }

  async flush(): Promise<void> {
    if (this.timer !== null) this.timers.clearTimeout(this.timer);
    this.timer = null;
    if (!this.dirty) return;
    const next = { ...this.current, ...this.pending };
    this.pending = {};
    this.dirty = false;
    try {
      await this.save(next);
      this.current = next;
    } catch (e) {
      // Keep what failed pending (newer changes win over it).
      this.pending = { ...next, ...this.pending };
      this.dirty = true;
      this.onError(e);
    }
  }
}
