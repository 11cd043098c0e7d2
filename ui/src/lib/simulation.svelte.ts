// The session's simulation as the UI sees it: its status (GET /api/v1/simulation, then the
// stream's "simulation" events), the history for the plots, and the frames. Frames arrive
// latest-wins; only the newest is decoded, once per animation frame.

import type { Api, HistoryRow, SimulationStatus } from './api';
import { decodeFrame, type Frame } from './binary';
import type { ColourMode } from './colour';
import type { Stream, StreamEvent } from './stream';

/** Rows of the plots kept in the browser (older ones are thinned by half). */
export const kMaxHistory = 2000;

/** The history row a "simulation" event carries: `last`, the newest row (docs/protocol.md). */
export function historyRowOf(e: Record<string, unknown>): HistoryRow | null {
  const r = e.last as HistoryRow | undefined;
  return r && typeof r === 'object' && typeof r.step === 'number' ? r : null;
}

/** Appends a row unless its step is already there; halves the rows past the cap. */
export function appendHistory(rows: HistoryRow[], row: HistoryRow, cap = kMaxHistory): HistoryRow[] {
  if (rows.length && rows[rows.length - 1].step >= row.step) return rows;
  const out = [...rows, row];
  return out.length > cap ? out.filter((_, i) => i % 2 === 0 || i === out.length - 1) : out;
}

/** The status before any simulation; GET /api/v1/simulation answers just {"status": "none"}. */
export const kNoSimulation: SimulationStatus = { status: 'none', step: 0, time_s: 0, cells: 0, particles: 0, steps_per_s: 0 };

export class SimulationModel {
  status = $state<SimulationStatus>({ ...kNoSimulation });
  history = $state<HistoryRow[]>([]);
  colourMode = $state<ColourMode>('type');
  frameCount = $state(0);
  /** Milliseconds the last frame took to upload and draw. */
  renderMs = $state(0);
  /** Whether the last frame came quantised (u16 positions). */
  lastQuantised = $state(false);
  lastFrame: Frame | null = null;
  private latest: ArrayBuffer | null = null;
  private scheduled = false;
  onFrame: ((frame: Frame) => void) | null = null;
  private readonly api: Api;

  constructor(api: Api, stream: Stream) {
    this.api = api;
    stream.on('simulation', (e) => this.event(e));
    stream.onFrame((buffer) => this.frame(buffer));
  }

  async refresh(): Promise<void> {
    const s = await this.api.get<SimulationStatus>('/api/v1/simulation');
    // The numbers the panel shows stay defined when the answer is {"status": "none"}.
    this.status = { ...kNoSimulation, ...s };
    this.history = s.history ?? [];
  }

  event(e: StreamEvent): void {
    const { type: _type, last: _last, ...rest } = e;
    this.status = { ...this.status, ...(rest as Partial<SimulationStatus>) };
    const row = historyRowOf(e);
    if (row) this.history = appendHistory(this.history, row);
  }

  private frame(buffer: ArrayBuffer): void {
    this.latest = buffer;
    if (this.scheduled) return;
    this.scheduled = true;
    requestAnimationFrame(() => {
      this.scheduled = false;
      const b = this.latest;
      this.latest = null;
      if (!b) return;
      try {
        this.lastFrame = decodeFrame(b);
      } catch (err) {
        console.warn(err);
        return;
      }
      this.frameCount++;
      this.lastQuantised = this.lastFrame.quantised;
      this.onFrame?.(this.lastFrame);
    });
  }

  /** The plots' columns: time (s), cells, mean and max stress. */
  columns(): number[][] {
    const h = this.history;
    return [h.map((r) => r.time_s), h.map((r) => r.cells), h.map((r) => r.mean_stress), h.map((r) => r.max_stress)];
  }
}
