// The UI's shared state (Svelte 5 runes) and the actions more than one panel or a shortcut needs:
// opening a state, jobs and toasts, landmark edits with undo, the view's click tools.

import {
  Api, ApiError, landmarkPosition, sameState, statePath,
  type CellType, type JobStarted, type StoredCell, type JobStatus, type Landmark, type LandmarkEditResult,
  type LandmarkSetInfo, type ProjectInfo, type StateRef,
} from './api';
import { firstCloudPath } from './ahead';
import { decodeCloud, decodeMesh } from './binary';
import { JobBook } from './jobs';
import { PolygonDraft, type Pin } from './polygon';
import type { Scene3D } from './scene3d';
import { DebouncedSaver, parseSession, type UiSession } from './session';
import { OptimiseModel } from './optimise.svelte';
import { SimulationModel } from './simulation.svelte';
import { Stream, streamUrl, type StreamEvent } from './stream';

export type Menu = 'import' | 'landmarks' | 'cells' | 'simulate' | 'save' | 'optimise';

/** The main menu, left to right as the paper's (Figs. 4, 5), plus Optimise. */
export const kMenus: { id: Menu; label: string; key: string }[] = [
  { id: 'import', label: 'Import', key: '1' },
  { id: 'landmarks', label: 'Landmarks', key: '2' },
  { id: 'cells', label: 'Cells', key: '3' },
  { id: 'simulate', label: 'Simulate', key: '4' },
  { id: 'save', label: 'Save', key: '5' },
  { id: 'optimise', label: 'Optimise', key: '6' },
];

export type Tool =
  | { kind: 'none' }
  | { kind: 'add-landmark' }
  | { kind: 'move-landmark'; id: number }
  | { kind: 'polygon' }
  | { kind: 'place-cell'; type: string };

export interface Toast {
  id: number;
  kind: 'error' | 'info';
  text: string;
  detail?: string;
}

export interface PickHit {
  hit: boolean;
  voxel: number;
  position_um: [number, number, number];
  grey: number;
  distance_um: number;
}

export interface StateSummary {
  ref: StateRef;
  time_h: number | null;
  label: string;
}

export interface LoadProgress {
  label: string;
  fraction: number;
}

export class App {
  menu = $state<Menu>('import');
  state = $state<StateRef | null>(null);
  project = $state<ProjectInfo | null>(null);
  jobs = $state<JobStatus[]>([]);
  toasts = $state<Toast[]>([]);
  tool = $state<Tool>({ kind: 'none' });
  connected = $state(false);
  stateInfo = $state<Record<string, unknown> | null>(null);
  cellTypes = $state<CellType[]>([]);
  /** The open state's stored cells (drawn whatever the menu). */
  cells = $state<StoredCell[]>([]);
  landmarkSet = $state('landmarks');
  /** The type a click places (Cells panel, key C). */
  placeType = $state('');
  landmarkSets = $state<LandmarkSetInfo[]>([]);
  landmarks = $state<Landmark[]>([]);
  selectedLandmarks = $state<number[]>([]);
  undoDepth = $state(0);
  redoDepth = $state(0);
  threshold = $state(0);
  cloudOpacity = $state(1);
  greyRange = $state<[number, number]>([0, 1]);
  cloudInfo = $state<{ count: number; total: number; stride: number } | null>(null);
  loading = $state<LoadProgress | null>(null);
  lastPick = $state<PickHit | null>(null);
  helpOpen = $state(false);
  pins = $state<Pin[]>([]);
  polygonClosed = $state(false);
  /** Bumped when the polygon closes (the Selections panel previews it). */
  polygonVersion = $state(0);
  layers = $state({ cloud: true, mesh: true, cells: true, landmarks: true, frame: true });

  readonly api: Api;
  readonly book = new JobBook();
  readonly stream: Stream;
  readonly saver: DebouncedSaver;
  readonly polygon = new PolygonDraft();
  readonly sim: SimulationModel;
  readonly opt: OptimiseModel;
  scene: Scene3D | null = null;
  private toastId = 0;
  private restoredCamera: UiSession['camera'] = null;

  constructor(api = new Api(), stream = new Stream(streamUrl(window.location))) {
    this.api = api;
    this.stream = stream;
    this.saver = new DebouncedSaver((s) => this.api.put('/api/v1/session', s), 800, undefined, (e) => this.error(e));
    this.book.onChange = () => {
      this.book.prune();
      this.jobs = [...this.book.jobs.values()];
    };
    this.stream.on('job', (e: StreamEvent) => this.book.update(e as unknown as JobStatus));
    this.stream.onConnection((c) => (this.connected = c));
    this.sim = new SimulationModel(this.api, this.stream);
    this.sim.onFrame = (f) => {
      if (this.sim.frameCount === 1) this.seeInside();
      if (!this.scene) return;
      // Upload and draw at once, timed: what a frame costs the page (shown in the Simulate panel).
      const t0 = performance.now();
      this.scene.setFrame(f, this.sim.colourMode);
      this.scene.renderNow();
      this.sim.renderMs = performance.now() - t0;
    };
    this.opt = new OptimiseModel(this.api, this.stream);
  }

  // ---- toasts and jobs -------------------------------------------------------------------------

  toast(text: string, kind: Toast['kind'] = 'info', detail?: string): void {
    const id = ++this.toastId;
    this.toasts = [...this.toasts, { id, kind, text, detail }];
    setTimeout(() => this.dismiss(id), kind === 'error' ? 9000 : 3500);
  }

  dismiss(id: number): void {
    this.toasts = this.toasts.filter((t) => t.id !== id);
  }

  /** Shows an error as a toast: the server's message, with where/expected as the detail. */
  error(e: unknown): void {
    if (e instanceof ApiError) {
      const detail = [e.where && `where: ${e.where}`, e.expected && `expected: ${e.expected}`].filter(Boolean).join(' · ');
      this.toast(e.message, 'error', detail || undefined);
    } else {
      this.toast(e instanceof Error ? e.message : String(e), 'error');
    }
  }

  /** Runs an action, turning a thrown error into a toast; resolves to undefined then. */
  async attempt<T>(action: () => Promise<T>): Promise<T | undefined> {
    try {
      return await action();
    } catch (e) {
      this.error(e);
      return undefined;
    }
  }

  /** Waits for a job to end (stream events; polls while the stream is away) and returns its
   *  result, or throws its error. */
  async finishJob<T>(id: string): Promise<T> {
    // Poll each second while the stream is away, and every 5 s anyway (an event the hub dropped).
    let tick = 0;
    const poll = setInterval(() => {
      if (this.connected && ++tick % 5 !== 0) return;
      this.api.get<JobStatus>(`/api/v1/jobs/${encodeURIComponent(id)}`).then((s) => this.book.update(s), () => {});
    }, 1000);
    this.book.update({ id, kind: '', state: 'running', stage: '', fraction: 0, ...this.book.jobs.get(id) });
    try {
      const end = await this.book.wait(id);
      if (end.state === 'done') return end.result as T;
      throw new ApiError(409, end.state === 'cancelled' ? 'cancelled' : 'internal', end.error?.message ?? `job ${id} ${end.state}`);
    } finally {
      clearInterval(poll);
    }
  }

  /** An answer that may be 202 {"job"} (long work) or the result itself. */
  async resultOf<T>(answer: T | JobStarted): Promise<T> {
    const a = answer as JobStarted;
    if (a && typeof a === 'object' && typeof a.job === 'string' && Object.keys(a).length === 1) return this.finishJob<T>(a.job);
    return answer as T;
  }

  cancelJob(id: string): Promise<unknown> {
    return this.attempt(() => this.api.post(`/api/v1/jobs/${encodeURIComponent(id)}/cancel`));
  }

  // ---- session ---------------------------------------------------------------------------------

  async start(): Promise<void> {
    this.stream.connect();
    // The project's listing does not depend on the session: both at once.
    const project = this.refreshProject();
    const session = parseSession(await this.attempt(() => this.api.get<unknown>('/api/v1/session')));
    this.saver.restore(session);
    if (session.menu && kMenus.some((m) => m.id === session.menu)) this.menu = session.menu as Menu;
    if (session.landmarkSet) this.landmarkSet = session.landmarkSet;
    if (session.colourMode === 'type' || session.colourMode === 'stress' || session.colourMode === 'field') this.sim.colourMode = session.colourMode;
    if (session.run) this.opt.run = session.run;
    void this.attempt(() => this.sim.refresh());
    void this.attempt(() => this.opt.listRuns());
    this.restoredCamera = session.camera ?? null;
    await project;
    const states = this.states();
    const first = session.state && states.some((s) => sameState(s.ref, session.state)) ? session.state : states[0]?.ref;
    if (first) await this.openState(first, session.threshold);
  }

  setMenu(menu: Menu): void {
    // A click tool belongs to its panel: leaving the panel leaves the tool.
    if (menu !== this.menu && this.tool.kind !== 'none') this.setTool({ kind: 'none' });
    this.menu = menu;
    this.saver.change({ menu });
  }

  cameraMoved(): void {
    if (this.scene) this.saver.change({ camera: this.scene.pose() });
  }

  async save(): Promise<void> {
    await this.saver.flush();
    const r = await this.attempt(() => this.api.post<{ saved: boolean; project: string }>('/api/v1/save'));
    if (r?.saved) this.toast(`Saved: ${r.project}`);
  }

  // ---- project and states ----------------------------------------------------------------------

  async refreshProject(): Promise<void> {
    const p = await this.attempt(() => this.api.get<ProjectInfo>('/api/v1/project'));
    if (p) this.project = p;
  }

  /** Every state of the project, series by series in index order. */
  states(): StateSummary[] {
    const out: StateSummary[] = [];
    for (const s of this.project?.catalogue?.series ?? [])
      for (const st of [...s.states].sort((a, b) => a.index - b.index))
        out.push({ ref: { series: s.name, index: st.index }, time_h: st.time_h, label: st.label });
    return out;
  }

  /** Opens a state: its record, cloud (with download progress), mesh, landmarks, cells. */
  async openState(ref: StateRef, threshold?: number): Promise<void> {
    this.state = { ...ref };
    this.saver.change({ state: ref });
    this.lastPick = null;
    this.clearPolygon();
    // Nothing of the previous state stays on screen, even when this one fails to load.
    this.scene?.setCloud(null);
    this.scene?.setMesh(null);
    this.scene?.setHighlight(null);
    this.scene?.setPreviewCells([], 1);
    this.scene?.setFig8(null);
    this.cloudInfo = null;
    await this.attempt(async () => {
      // The record and the first cloud at once: the picture does not wait for the record.
      const info = this.api.get<Record<string, unknown>>(statePath(ref));
      info.catch(() => {});  // awaited below; a failure is reported there
      this.loading = { label: `Voxels of ${ref.series} #${ref.index}`, fraction: 0 };
      const label = this.loading.label;
      // A first picture from at most kFirstCloudPoints (ahead.ts) voxels, then the whole cloud (up to the
      // server's 1 M default) in its place: a large scan shows at once and fills in.
      const first = decodeCloud(
        await this.api.binary(firstCloudPath(ref), (f) => (this.loading = { label, fraction: 0.5 * f })),
      );
      if (!sameState(this.state, ref)) return;
      this.showCloud(first, threshold, true);
      // The first picture now, not at the next animation frame (the benchmark reads this mark).
      performance.mark('boodle:cloud-shown');
      const record = await info;
      if (!sameState(this.state, ref)) return;
      this.stateInfo = record;
      if (first.count < first.total) {
        const whole = decodeCloud(
          await this.api.binary(statePath(ref, '/cloud'), (f) => (this.loading = { label, fraction: 0.5 + 0.4 * f })),
        );
        if (!sameState(this.state, ref)) return;
        this.showCloud(whole, this.threshold, false);
      }
      this.loading = { label: 'Tissue mesh', fraction: 0.95 };
      const mesh = await this.api.binary(statePath(ref, '/mesh')).then(decodeMesh, () => null);
      if (sameState(this.state, ref)) this.scene?.setMesh(mesh);
    }).finally(() => (this.loading = null));
    await Promise.all([this.loadLandmarks(), this.loadCellTypes()]);
    await this.loadCells();
  }

  /** Draws a decoded voxel cloud at `threshold` (the cloud's minimum grey when undefined);
   *  `fit` places the camera (the restored pose, else the whole cloud). */
  private showCloud(cloud: ReturnType<typeof decodeCloud>, threshold: number | undefined, fit: boolean): void {
    this.cloudInfo = { count: cloud.count, total: cloud.total, stride: cloud.stride };
    this.greyRange = [cloud.greyMin, cloud.greyMax];
    this.threshold = threshold ?? cloud.greyMin;
    this.scene?.setCloud(cloud);
    this.scene?.setThreshold(this.threshold);
    if (fit) {
      if (this.restoredCamera) this.scene?.setPose(this.restoredCamera);
      else this.scene?.fit();
      this.restoredCamera = null;
    }
    this.scene?.renderNow();
  }

  /** Reloads the open state's cells and draws them (after a place, populate or remove). */
  async loadCells(): Promise<void> {
    if (!this.state) return;
    const state = this.state;
    const list = await this.attempt(() => this.api.get<StoredCell[]>(statePath(state, '/cells')));
    if (!sameState(this.state, state)) return;
    this.cells = Array.isArray(list) ? list : [];
    this.scene?.setCells(this.cells.map((c) => ({ position_um: c.position_um, radius_um: c.radius_um, typeIndex: this.typeIndex(c.type) })));
  }

  setColourMode(mode: SimulationModel['colourMode']): void {
    this.sim.colourMode = mode;
    this.saver.change({ colourMode: mode });
    if (this.sim.lastFrame) this.scene?.setFrame(this.sim.lastFrame, mode);
  }

  setCloudOpacity(opacity: number): void {
    this.cloudOpacity = opacity;
    this.scene?.setCloudOpacity(opacity);
  }

  /** Lets what is inside the tissue (simulated cells, Fig. 8's hulls) show through the voxels. */
  seeInside(): void {
    if (this.cloudOpacity > 0.3) this.setCloudOpacity(0.15);
  }

  setThreshold(grey: number): void {
    this.threshold = grey;
    this.scene?.setThreshold(grey);
    this.saver.change({ threshold: grey });
  }

  toggleLayer(layer: keyof App['layers']): void {
    this.layers[layer] = !this.layers[layer];
    this.scene?.setLayerVisible(layer, this.layers[layer]);
  }

  async loadCellTypes(): Promise<void> {
    if (!this.state) return;
    const state = this.state;
    const types = await this.attempt(() => this.api.get<CellType[]>(statePath(state, '/cell-types')));
    this.cellTypes = Array.isArray(types) ? types : [];
    // A particle drawn about as wide as a cell's share: 2 r / cbrt(particles).
    const t = this.cellTypes[0];
    if (this.scene && t && t.radius_um > 0) this.scene.frameSizeUm = Math.max(1, (2 * t.radius_um) / Math.cbrt(Math.max(1, t.particles)));
  }

  typeIndex(name: string): number {
    const i = this.cellTypes.findIndex((t) => t.name === name);
    return i >= 0 ? i : this.cellTypes.length;
  }

  // ---- landmarks -------------------------------------------------------------------------------

  private setPath(rest = ''): string {
    return statePath(this.state!, `/landmarks/${encodeURIComponent(this.landmarkSet)}${rest}`);
  }

  // Bumped by every landmark answer, so a slow reload never overwrites a newer edit's set.
  private landmarkSeq = 0;

  /** Reloads the sets and the chosen set's landmarks; `keepSet` keeps a chosen set that is not
   *  stored yet (a new one), else an unknown set falls back to the state's first. */
  async loadLandmarks(keepSet = false): Promise<void> {
    if (!this.state) return;
    const state = this.state;
    const mine = ++this.landmarkSeq;
    const sets = await this.attempt(() => this.api.get<LandmarkSetInfo[]>(statePath(state, '/landmarks')));
    this.landmarkSets = Array.isArray(sets) ? sets : [];
    if (!keepSet && !this.landmarkSets.some((s) => s.name === this.landmarkSet) && this.landmarkSets.length)
      this.landmarkSet = this.landmarkSets[0].name;
    const info = this.landmarkSets.find((s) => s.name === this.landmarkSet);
    if (!info) return mine === this.landmarkSeq ? this.showLandmarks([], 0, 0) : undefined;
    const set = await this.attempt(() => this.api.get<{ landmarks: Landmark[] }>(this.setPath()));
    if (mine === this.landmarkSeq && sameState(state, this.state)) this.showLandmarks(set?.landmarks ?? [], info.undo_depth, info.redo_depth);
  }

  chooseSet(name: string): void {
    this.landmarkSet = name;
    this.selectedLandmarks = [];
    this.saver.change({ landmarkSet: name });
    void this.loadLandmarks(true);
  }

  showLandmarks(list: Landmark[], undo: number, redo: number): void {
    this.landmarks = list;
    this.undoDepth = undo;
    this.redoDepth = redo;
    this.selectedLandmarks = this.selectedLandmarks.filter((id) => list.some((l) => l.id === id));
    this.redrawLandmarks();
  }

  redrawLandmarks(): void {
    this.scene?.setLandmarks(
      this.landmarks.flatMap((l) => {
        const p = landmarkPosition(l);
        return p ? [{ id: l.id, label: l.label, position: p, visible: l.visible, selected: this.selectedLandmarks.includes(l.id) }] : [];
      }),
    );
  }

  private applyEdit(r: LandmarkEditResult | undefined): void {
    if (!r) return;
    ++this.landmarkSeq;
    this.showLandmarks(r.set?.landmarks ?? [], r.undo_depth, r.redo_depth);
    const info = this.landmarkSets.find((s) => s.name === this.landmarkSet);
    if (!info) void this.loadLandmarks(true);
  }

  async editLandmark(body: Record<string, unknown>): Promise<void> {
    if (!this.state) return this.toast('Import or open a state first', 'error');
    this.applyEdit(await this.attempt(() => this.api.post<LandmarkEditResult>(this.setPath('/edit'), body)));
  }

  async undo(): Promise<void> {
    if (!this.state || this.undoDepth === 0) return;
    this.applyEdit(await this.attempt(() => this.api.post<LandmarkEditResult>(this.setPath('/undo'))));
  }

  async redo(): Promise<void> {
    if (!this.state || this.redoDepth === 0) return;
    this.applyEdit(await this.attempt(() => this.api.post<LandmarkEditResult>(this.setPath('/redo'))));
  }

  nextLandmarkLabel(): string {
    const used = new Set(this.landmarks.map((l) => l.label));
    for (let i = this.landmarks.length + 1; ; ++i) if (!used.has(`L${i}`)) return `L${i}`;
  }

  // ---- the view's click tools ------------------------------------------------------------------

  setTool(tool: Tool): void {
    this.tool = tool;
    if (tool.kind !== 'polygon') this.clearPolygon();
  }

  clearPolygon(): void {
    this.polygon.clear();
    this.pins = [];
    this.polygonClosed = false;
  }

  async pick(clientX: number, clientY: number): Promise<PickHit | null> {
    if (!this.scene || !this.state) return null;
    const ray = this.scene.rayAt(clientX, clientY);
    const state = this.state;
    const hit = await this.attempt(() => this.api.post<PickHit>('/api/v1/pick', { state, ...ray }));
    if (!hit) return null;
    this.lastPick = hit;
    return hit.hit ? hit : null;
  }

  /** A landmark dragged and dropped at a client-space point: moved to the voxel under it. */
  async dropLandmark(id: number, clientX: number, clientY: number): Promise<void> {
    const hit = await this.pick(clientX, clientY);
    if (hit) await this.editLandmark({ op: 'move', id, position_um: hit.position_um });
    else this.redrawLandmarks();
  }

  /** A click (not a drag) on the 3D view, by the active tool. */
  async viewClick(clientX: number, clientY: number): Promise<void> {
    const tool = this.tool;
    if (tool.kind === 'polygon') {
      const r = this.scene?.pointOnViewPlane(clientX, clientY);
      if (!r || !this.scene) return;
      const rect = this.scene.renderer.domElement.getBoundingClientRect();
      const what = this.polygon.click({ x: clientX - rect.left, y: clientY - rect.top, world: r });
      this.pins = [...this.polygon.pins];
      if (what === 'closed') {
        this.polygonClosed = true;
        this.polygonVersion++;
      }
      return;
    }
    const hit = await this.pick(clientX, clientY);
    if (!hit) {
      if (tool.kind !== 'none') this.toast('No tissue under the pointer: click on the voxels or the surface', 'error');
      return;
    }
    if (tool.kind === 'add-landmark') {
      await this.editLandmark({ op: 'add', label: this.nextLandmarkLabel(), position_um: hit.position_um });
    } else if (tool.kind === 'move-landmark') {
      await this.editLandmark({ op: 'move', id: tool.id, position_um: hit.position_um });
      this.setTool({ kind: 'none' });
    } else if (tool.kind === 'place-cell') {
      const state = this.state!;
      const cell = await this.attempt(() => this.api.post(statePath(state, '/cells'), { type: tool.type, voxel: hit.voxel }));
      if (cell) await this.loadCells();
    }
  }
}
