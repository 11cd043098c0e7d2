// Requests sent ahead: the page's first answers asked for before its code has started. Opening a
// state costs the server a scan load (a few hundred ms for a 1 M-voxel cloud) and the page as much
// again to start (three.js, the WebGL context, the first shaders); sent in sequence, the first
// picture waits for both. sendFirstRequests asks for the session and then its state's record and
// first cloud at once, before the app mounts; the app's Api reads these answers through
// AheadFetch instead of asking again. The session's state may be gone by then: the app then
// opens another and what was sent ahead is never read (a few wasted bytes, no wrong answer).
import { kApiBase, statePath, type Fetch, type StateRef } from './api';

/** Voxels in the first picture of a state (app.svelte.ts asks for the same). */
export const kFirstCloudPoints = 200_000;

/** The path of a state's first cloud. */
export function firstCloudPath(state: StateRef): string {
  return statePath(state, `/cloud?max_points=${kFirstCloudPoints}`);
}

/** A Fetch that answers a plain GET of a path sent ahead with that answer, once; everything else,
 *  and the same path again, goes to `inner`. */
export class AheadFetch {
  private readonly inner: Fetch;
  private readonly sent = new Map<string, Promise<Response>>();
  constructor(inner: Fetch) {
    this.inner = inner;
  }

  /** Sends GET `path` now, for the first fetch of it. */
  send(path: string): Promise<Response> {
    const answer = this.inner(path, { method: 'GET', credentials: 'same-origin' });
    answer.catch(() => {});  // read (and reported) by the fetch that takes it, if any
    this.sent.set(path, answer);
    return answer;
  }

  /** Paths sent ahead and not yet taken. */
  pending(): string[] {
    return [...this.sent.keys()];
  }

  readonly fetch: Fetch = (input, init) => {
    const method = (init?.method ?? 'GET').toUpperCase();
    const answer = method === 'GET' && init?.body === undefined ? this.sent.get(input) : undefined;
    if (!answer) return this.inner(input, init);
    this.sent.delete(input);
    return answer;
  };
}

function isStateRef(v: unknown): v is StateRef {
  const s = v as StateRef | null;
  return !!s && typeof s === 'object' && typeof s.series === 'string' && Number.isInteger(s.index);
}

/** Sends the session, then (without waiting for anyone) its state's record and first cloud. Never
 *  throws: a failure is seen again by the app when it asks itself. */
export async function sendFirstRequests(ahead: AheadFetch): Promise<void> {
  try {
    const res = await ahead.send(`${kApiBase}/session`);
    if (!res.ok) return;
    const session = (await res.clone().json()) as { state?: unknown };
    if (!isStateRef(session?.state)) return;
    ahead.send(statePath(session.state));
    ahead.send(firstCloudPath(session.state));
  } catch {
    // the app's own requests report it
  }
}
