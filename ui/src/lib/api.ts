// The REST client of API v1 (docs/protocol.md, tools' API plan). One fetch wrapper turns the
// server's JSON errors {"error": {"code", "where", "what", "expected", "message"}} into ApiError,
// so every panel shows the same toast. The auth cookie is set by the server from the page's
// ?token=, and same-origin fetches carry it: the client never handles the token itself.

export type ErrorCode =
  | 'invalid_argument' | 'format' | 'unsupported' | 'not_found' | 'conflict' | 'cancelled'
  | 'io' | 'internal' | 'unauthorised' | 'network' | 'unknown';

export class ApiError extends Error {
  readonly status: number;
  readonly code: ErrorCode;
  readonly where: string;
  readonly what: string;
  readonly expected: string;
  constructor(status: number, code: ErrorCode, message: string, where = '', what = '', expected = '') {
    super(message);
    this.name = 'ApiError';
    this.status = status;
    this.code = code;
    this.where = where;
    this.what = what;
    this.expected = expected;
  }
}

const kCodes: readonly ErrorCode[] = [
  'invalid_argument', 'format', 'unsupported', 'not_found', 'conflict', 'cancelled', 'io', 'internal',
];

function codeOf(status: number, code: unknown): ErrorCode {
  if (typeof code === 'string' && (kCodes as readonly string[]).includes(code)) return code as ErrorCode;
  if (status === 401 || status === 403) return 'unauthorised';
  return 'unknown';
}

/** The ApiError for an HTTP answer that is not ok, from its body text (JSON or not). */
export function errorFromResponse(status: number, statusText: string, body: string): ApiError {
  let parsed: unknown;
  try {
    parsed = JSON.parse(body);
  } catch {
    parsed = undefined;
  }
  const e = (parsed as { error?: Record<string, unknown> } | undefined)?.error;
  if (e && typeof e === 'object') {
    const str = (k: string) => (typeof e[k] === 'string' ? (e[k] as string) : '');
    const message = str('message') || [str('where'), str('what')].filter(Boolean).join(': ') || `HTTP ${status}`;
    return new ApiError(status, codeOf(status, e.code), message, str('where'), str('what'), str('expected'));
  }
  if (status === 401 || status === 403)
    return new ApiError(status, 'unauthorised', 'Not signed in: open the address that `boodle serve` printed (with ?token=…).');
  const text = body.trim().slice(0, 200);
  return new ApiError(status, 'unknown', `HTTP ${status} ${statusText}${text ? `: ${text}` : ''}`);
}

/** Reads a response with a known length chunk by chunk, reporting the fraction downloaded. */
async function readWithProgress(res: Response, onFraction: (f: number) => void): Promise<ArrayBuffer> {
  const total = Number(res.headers.get('Content-Length') ?? 0);
  if (!res.body || !total) return res.arrayBuffer();
  const out = new Uint8Array(total);
  const reader = res.body.getReader();
  let got = 0;
  for (;;) {
    const { done, value } = await reader.read();
    if (done) break;
    if (got + value.length > total) return new Blob([out.subarray(0, got), value]).arrayBuffer();
    out.set(value, got);
    got += value.length;
    onFraction(got / total);
  }
  return out.buffer.slice(0, got);
}

export type Fetch = (input: string, init?: RequestInit) => Promise<Response>;

export const kApiBase = '/api/v1';

export interface StateRef {
  series: string;
  index: number;
}

/** STATE: /api/v1/states/{series}/{index}, the series percent-encoded. */
export function statePath(state: StateRef, rest = ''): string {
  return `${kApiBase}/states/${encodeURIComponent(state.series)}/${state.index}${rest}`;
}

export function sameState(a: StateRef | null | undefined, b: StateRef | null | undefined): boolean {
  return !!a && !!b && a.series === b.series && a.index === b.index;
}

function query(params?: Record<string, string | number | undefined>): string {
  if (!params) return '';
  const q = new URLSearchParams();
  for (const [k, v] of Object.entries(params)) if (v !== undefined) q.set(k, String(v));
  const s = q.toString();
  return s ? `?${s}` : '';
}

export class Api {
  private readonly fetchFn: Fetch;
  constructor(fetchFn: Fetch = (i, init) => fetch(i, init)) {
    this.fetchFn = fetchFn;
  }

  private async send(method: string, path: string, body?: unknown): Promise<Response> {
    const init: RequestInit = { method, credentials: 'same-origin', headers: {} };
    if (body !== undefined) {
      init.body = JSON.stringify(body);
      init.headers = { 'Content-Type': 'application/json' };
    }
    let res: Response;
    try {
      res = await this.fetchFn(path, init);
    } catch (e) {
      throw new ApiError(0, 'network', `The server does not answer (${method} ${path}): ${(e as Error).message}`);
    }
    if (!res.ok) throw errorFromResponse(res.status, res.statusText, await res.text());
    return res;
  }

  async json<T>(method: string, path: string, body?: unknown): Promise<T> {
    const res = await this.send(method, path, body);
    const text = await res.text();
    if (!text) return {} as T;
    try {
      return JSON.parse(text) as T;
    } catch {
      throw new ApiError(res.status, 'format', `${method} ${path}: the answer is not JSON`);
    }
  }

  /** A binary download; `onFraction` sees the fraction received when the length is known. */
  async binary(path: string, onFraction?: (f: number) => void): Promise<ArrayBuffer> {
    const res = await this.send('GET', path);
    return onFraction ? readWithProgress(res, onFraction) : res.arrayBuffer();
  }

  get<T>(path: string, params?: Record<string, string | number | undefined>): Promise<T> {
    return this.json<T>('GET', path + query(params));
  }
  post<T>(path: string, body: unknown = {}): Promise<T> {
    return this.json<T>('POST', path, body);
  }
  put<T>(path: string, body: unknown): Promise<T> {
    return this.json<T>('PUT', path, body);
  }
  del<T>(path: string): Promise<T> {
    return this.json<T>('DELETE', path);
  }
}

/** A job started by a 202 answer. */
export interface JobStarted {
  job: string;
}

/** POST /api/v1/runs and /runs/{name}/resume: 202 {job, run}. */
export interface RunStarted extends JobStarted {
  run: string;
}

/** The JSON shapes the UI reads (a subset of what the server sends; unknown keys are kept). */
export interface JobStatus {
  id: string;
  kind: string;
  state: 'running' | 'done' | 'failed' | 'cancelled';
  stage: string;
  fraction: number;
  note?: string;
  result?: unknown;
  error?: { message?: string };
}

export interface CatalogueState {
  index: number;
  time_h: number | null;
  label: string;
  scan?: { stats?: Record<string, unknown>; source_path?: string };
}

export interface ProjectInfo {
  project: string;
  catalogue: { project: { name: string; path: string }; series: { name: string; states: CatalogueState[] }[] };
}

export interface BrowseAnswer {
  path: string;
  parent: string | null;
  roots: string[];
  entries: { name: string; kind: 'dir' | 'file'; format: string | null }[];
}

export interface Landmark {
  id: number;
  label: string;
  kind?: 'point' | 'curve' | 'closed_curve';
  /** A point landmark's position is points_um[0] (LPS µm). */
  points_um: number[][];
  visible: boolean;
  description?: string;
}

export interface LandmarkSet {
  name: string;
  landmarks: Landmark[];
}

export interface LandmarkEditResult {
  set: LandmarkSet;
  undo_depth: number;
  redo_depth: number;
}

export interface LandmarkSetInfo {
  name: string;
  landmarks: number;
  undo_depth: number;
  redo_depth: number;
}

export function landmarkPosition(l: Landmark): [number, number, number] | null {
  const p = l.points_um?.[0];
  return p && p.length >= 3 ? [p[0], p[1], p[2]] : null;
}

export interface SelectionInfo {
  name: string;
  landmark_set?: string;
  spec?: { mode: string };
  stats?: { voxel_count: number; mean_grey: number };
  voxels?: number[];
}

export interface CellType {
  name: string;
  radius_um: number;
  particles: number;
}

export interface StoredCell {
  id: number;
  type: string;
  position_um: [number, number, number];
  radius_um: number;
}

export interface PreviewCell {
  type: string;
  position_um: [number, number, number];
}

/** POPULATED (docs/protocol.md "Cells and population"); a preview adds PREVIEW's
 *  `preview_cells` (population order) and `cell_types` (the legend). */
export interface PopulateAnswer {
  selection: string;
  cells: number;
  per_type: Record<string, number>;
  expected_cells?: number;
  covered?: number;
  preview_cells?: PreviewCell[];
  cell_types?: CellType[];
}

export function populateCount(a: PopulateAnswer): number {
  return a.preview_cells ? a.preview_cells.length : a.cells;
}

export interface HistoryRow {
  step: number;
  time_s: number;
  cells: number;
  mean_stress: number;
  max_stress: number;
}

export interface SimulationStatus {
  status: 'none' | 'ready' | 'running' | 'paused' | 'finished';
  step: number;
  time_s: number;
  cells: number;
  particles: number;
  steps_per_s: number;
  speed?: { steps_per_s: number | null; frame_every: number };
  history_stride?: number;
  /** The newest history row (every STATUS and "simulation" event). */
  last?: HistoryRow;
  history?: HistoryRow[];
}

export interface GenomeRecord {
  bits?: string;
  fitness: number;
  rating?: number;
  values?: Record<string, number> | number[];
  targets?: { time_s: number; cells: number; f?: number; d_um?: number }[];
}

export interface GenerationRecord {
  generation: number;
  best_fitness: number;
  mean_fitness: number;
  best?: number;
  genomes?: GenomeRecord[];
}

export interface RunRecord {
  name: string;
  status: string;
  generations_done: number;
}

export interface RunDetail extends RunRecord {
  generations: GenerationRecord[];
  experiment?: { targets?: { time_s: number; cells?: number }[] };
}

export interface HullJson {
  vertices: number[][] | number[];
  triangles: number[][] | number[];
}

export interface BestTarget {
  time_s: number;
  F: number;
  d: number;
  cells: number;
  hull: HullJson;
  target_hull: HullJson;
  segments: number[][][];
}
