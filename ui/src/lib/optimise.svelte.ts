// A GA run as the UI sees it: the run's generations (GET /api/v1/runs/{name}), the stream's
// "generation" events for the live fitness plot, and the job that runs it (pause = cancel).

import type { Api, BestTarget, GenerationRecord, RunDetail, RunRecord } from './api';
import type { Stream, StreamEvent } from './stream';

export interface FitnessPoint {
  generation: number;
  best: number;
  mean: number;
}

/** Adds or replaces the point of a generation, keeping generation order. */
export function mergePoint(points: FitnessPoint[], p: FitnessPoint): FitnessPoint[] {
  const out = points.filter((x) => x.generation !== p.generation);
  out.push(p);
  return out.sort((a, b) => a.generation - b.generation);
}

export function pointsOf(generations: GenerationRecord[]): FitnessPoint[] {
  return generations.map((g) => ({ generation: g.generation, best: g.best_fitness, mean: g.mean_fitness }));
}

export class OptimiseModel {
  runs = $state<RunRecord[]>([]);
  run = $state<string>('');
  detail = $state<RunDetail | null>(null);
  points = $state<FitnessPoint[]>([]);
  jobId = $state<string | null>(null);
  private readonly api: Api;
  private reloadTimer: ReturnType<typeof setTimeout> | null = null;

  /** Phenotypes of stored genomes for the gallery's thumbnails, by "run/generation/genome". */
  private phenotypes = new Map<string, Promise<BestTarget[]>>();
  /** One re-evaluation at a time: each waits for the one before (a thumbnail costs seconds). */
  private queue: Promise<unknown> = Promise.resolve();

  constructor(api: Api, stream: Stream) {
    this.api = api;
    stream.on('generation', (e) => this.event(e));
  }

  event(e: StreamEvent): void {
    if (typeof e.run === 'string' && this.run && e.run !== this.run) return;
    if (typeof e.generation !== 'number') return;
    if (!this.run && typeof e.run === 'string') this.run = e.run;
    this.points = mergePoint(this.points, { generation: e.generation, best: Number(e.best), mean: Number(e.mean) });
    // The gallery needs the generation's genomes: reload the run once the events calm down.
    if (this.reloadTimer) clearTimeout(this.reloadTimer);
    this.reloadTimer = setTimeout(() => void this.load().catch(() => {}), 300);
  }

  async listRuns(): Promise<void> {
    const r = await this.api.get<RunRecord[]>('/api/v1/runs');
    this.runs = Array.isArray(r) ? r : [];
  }

  async load(): Promise<void> {
    if (!this.run) return;
    const d = await this.api.get<RunDetail>(`/api/v1/runs/${encodeURIComponent(this.run)}`);
    this.detail = d;
    this.points = pointsOf(d.generations ?? []);
  }

  /** The targets (hulls, cells) of a stored genome's phenotype: GET /runs/{name}/best with
   *  ?generation and ?genome, queued behind the earlier ones and kept (a stored genome's phenotype
   *  does not change). A failure is not kept, so a later look tries again. */
  phenotype(generation: number, genome: number): Promise<BestTarget[]> {
    const key = `${this.run}/${generation}/${genome}`;
    const known = this.phenotypes.get(key);
    if (known) return known;
    const url = `/api/v1/runs/${encodeURIComponent(this.run)}/best?generation=${generation}&genome=${genome}`;
    const next = this.queue.then(() => this.api.get<{ targets: BestTarget[] }>(url)).then((r) => r.targets ?? []);
    this.queue = next.catch(() => undefined);
    this.phenotypes.set(key, next);
    next.catch(() => this.phenotypes.delete(key));
    return next;
  }

  /** The newest generation (the one a rating weighs into the next breeding). */
  current(): GenerationRecord | null {
    const g = this.detail?.generations ?? [];
    return g.length ? g[g.length - 1] : null;
  }

  /** Cells of each generation's best genome at each target time, and the target's own count
   *  where the experiment gives one (a flat line): the paper's "cells against the targets". */
  targetPlot(): { series: { label: string; colour: string }[]; data: number[][] } {
    const gens = this.detail?.generations ?? [];
    const targets = this.detail?.experiment?.targets ?? [];
    const n = Math.max(targets.length, ...gens.map((g) => g.genomes?.[g.best ?? 0]?.targets?.length ?? 0));
    const kColours = ['#7fd17f', '#6fa8ff', '#f0a040', '#e070d0'];
    const series: { label: string; colour: string }[] = [];
    const data: number[][] = [gens.map((g) => g.generation)];
    for (let i = 0; i < Math.min(n, kColours.length); ++i) {
      const t = targets[i]?.time_s ?? gens[0]?.genomes?.[0]?.targets?.[i]?.time_s ?? i;
      series.push({ label: `cells at ${t} s`, colour: kColours[i] });
      data.push(gens.map((g) => g.genomes?.[g.best ?? 0]?.targets?.[i]?.cells ?? NaN));
      const want = targets[i]?.cells;
      if (typeof want === 'number') {
        series.push({ label: `target at ${t} s`, colour: kColours[i] + '88' });
        data.push(gens.map(() => want));
      }
    }
    return { series, data };
  }

  columns(): number[][] {
    return [this.points.map((p) => p.generation), this.points.map((p) => p.best), this.points.map((p) => p.mean)];
  }
}
