// Jobs of the session as the stream reports them ({"type": "job", ...status}), and a promise per
// job that the panels await. Without the stream (reconnecting) the waiters poll GET /jobs/{id}.

import type { JobStatus } from './api';

export function isFinished(j: JobStatus): boolean {
  return j.state === 'done' || j.state === 'failed' || j.state === 'cancelled';
}

export class JobBook {
  readonly jobs = new Map<string, JobStatus>();
  private readonly waiters = new Map<string, ((j: JobStatus) => void)[]>();
  onChange: (() => void) | null = null;

  /** Takes a status (from an event or a poll); resolves the job's waiters once it has ended. */
  update(status: JobStatus): void {
    if (!status || typeof status.id !== 'string') return;
    const before = this.jobs.get(status.id);
    this.jobs.set(status.id, { ...before, ...status });
    const now = this.jobs.get(status.id)!;
    if (isFinished(now)) {
      for (const w of this.waiters.get(status.id) ?? []) w(now);
      this.waiters.delete(status.id);
    }
    this.onChange?.();
  }

  /** Resolves with the job's final status (done, failed or cancelled). */
  wait(id: string): Promise<JobStatus> {
    const known = this.jobs.get(id);
    if (known && isFinished(known)) return Promise.resolve(known);
    return new Promise((resolve) => {
      const list = this.waiters.get(id) ?? [];
      list.push(resolve);
      this.waiters.set(id, list);
    });
  }

  waiting(): string[] {
    return [...this.waiters.keys()];
  }

  /** Forgets finished jobs older than the newest `keep`. */
  prune(keep = 20): void {
    const finished = [...this.jobs.values()].filter(isFinished);
    for (const j of finished.slice(0, Math.max(0, finished.length - keep))) this.jobs.delete(j.id);
  }
}
