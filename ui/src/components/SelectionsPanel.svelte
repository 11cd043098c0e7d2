<script lang="ts">
  // Selections: a sphere around landmarks (radius slider), the k nearest voxels, a polygon drawn
  // on the screen and selected along the view direction (Fig. 6), or the union, intersection or
  // difference of two stored selections. Every change previews live (preview: true stores
  // nothing), showing the voxel count and mean grey; "Save" stores it under its name.
  import type { App } from '../lib/app.svelte';
  import { statePath, type SelectionInfo } from '../lib/api';
  import Param from './Param.svelte';

  let { app }: { app: App } = $props();
  type Mode = 'sphere' | 'knn' | 'polygon' | 'union' | 'intersection' | 'difference';
  let mode = $state<Mode>('sphere');
  let radius = $state(40);
  let k = $state(200);
  let name = $state('selection-1');
  let a = $state('');
  let b = $state('');
  let replace = $state(false);
  let stored = $state<SelectionInfo[]>([]);
  let preview = $state<SelectionInfo | null>(null);
  let shown = $state<string | null>(null);
  let timer: ReturnType<typeof setTimeout> | null = null;
  let seq = 0;

  async function loadStored() {
    if (!app.state) return;
    const state = app.state;
    const r = await app.attempt(() => app.api.get<SelectionInfo[]>(statePath(state, '/selections')));
    stored = Array.isArray(r) ? r : [];
  }

  $effect(() => {
    void app.state;
    void loadStored();
  });

  function body(previewOnly: boolean): Record<string, unknown> | null {
    const out: Record<string, unknown> = { name, mode, replace, preview: previewOnly };
    if (mode === 'sphere' || mode === 'knn') {
      out.set = app.landmarkSet;
      if (app.selectedLandmarks.length) out.landmarks = app.selectedLandmarks;
      if (!app.landmarks.length) return null;
      if (mode === 'sphere') out.radius_um = radius;
      else out.k = k;
    } else if (mode === 'polygon') {
      if (!app.polygonClosed) return null;
      out.pins_um = app.polygon.worldPins();
      out.view_dir = app.scene?.viewDirection();
    } else {
      if (!a || !b) return null;
      out.a = a;
      out.b = b;
    }
    return out;
  }

  /** A preview after a quiet 150 ms; an older answer arriving late is dropped. */
  function schedulePreview() {
    if (timer) clearTimeout(timer);
    timer = setTimeout(runPreview, 150);
  }

  async function runPreview() {
    const req = body(true);
    if (!req || !app.state) return;
    const state = app.state;
    const mine = ++seq;
    const r = await app.attempt(() => app.api.post<SelectionInfo>(statePath(state, '/selections'), req));
    if (!r || mine !== seq) return;
    preview = r;
    shown = null;
    app.scene?.setHighlight(r.voxels ?? []);
  }

  async function save() {
    const req = body(false);
    if (!req || !app.state) return app.toast(mode === 'polygon' ? 'Draw and close a polygon first' : 'Nothing to select yet', 'error');
    const state = app.state;
    const r = await app.attempt(() => app.api.post<SelectionInfo>(statePath(state, '/selections'), req));
    if (!r) return;
    app.toast(`Stored selection ${r.name}: ${r.stats?.voxel_count ?? '?'} voxels`);
    await loadStored();
    name = nextName();
  }

  function nextName(): string {
    const used = new Set(stored.map((s) => s.name));
    for (let i = 1; ; ++i) if (!used.has(`selection-${i}`)) return `selection-${i}`;
  }

  async function show(s: SelectionInfo) {
    if (!app.state) return;
    const state = app.state;
    if (shown === s.name) {
      shown = null;
      app.scene?.setHighlight(null);
      return;
    }
    const r = await app.attempt(() => app.api.get<SelectionInfo>(statePath(state, `/selections/${encodeURIComponent(s.name)}`)));
    if (!r) return;
    shown = s.name;
    preview = null;
    app.scene?.setHighlight(r.voxels ?? []);
  }

  async function remove(s: SelectionInfo) {
    if (!app.state) return;
    const state = app.state;
    await app.attempt(() => app.api.del(statePath(state, `/selections/${encodeURIComponent(s.name)}`)));
    if (shown === s.name) app.scene?.setHighlight(null);
    await loadStored();
  }

  function setMode(m: Mode) {
    mode = m;
    preview = null;
    app.scene?.setHighlight(null);
    app.setTool(m === 'polygon' ? { kind: 'polygon' } : { kind: 'none' });
    schedulePreview();
  }

  // Re-preview when the landmarks chosen or the polygon change.
  $effect(() => {
    void app.selectedLandmarks;
    void app.polygonVersion;
    void app.landmarks;
    schedulePreview();
  });

  const stats = $derived(preview?.stats);
</script>

<div data-testid="panel-selections">
  <div class="modes">
    {#each [['sphere', 'Sphere'], ['knn', 'k nearest'], ['polygon', 'Polygon'], ['union', '∪'], ['intersection', '∩'], ['difference', '∖']] as [m, label] (m)}
      <button class:active={mode === m} data-testid={`selection-mode-${m}`} onclick={() => setMode(m as Mode)}
        title={{ sphere: 'Voxels within a radius of the landmarks', knn: 'The k voxels nearest each landmark', polygon: 'Voxels inside a polygon drawn on the screen, along the view direction', union: 'Voxels in A or B', intersection: 'Voxels in A and B', difference: 'Voxels in A but not B' }[m]}>{label}</button>
    {/each}
  </div>

  {#if mode === 'sphere' || mode === 'knn'}
    <p class="muted">Around {app.selectedLandmarks.length ? `${app.selectedLandmarks.length} chosen` : `all ${app.landmarks.length}`} landmark(s) of set “{app.landmarkSet}” (tick them in Landmarks).</p>
    {#if mode === 'sphere'}
      <Param label="Radius" unit="µm" tip="Radius of the selection sphere around each landmark" min={1} max={500} step={1} bind:value={radius} oninput={schedulePreview} testid="selection-radius" />
    {:else}
      <Param label="k" unit="voxels" tip="Number of nearest voxels selected per landmark" min={1} max={5000} step={1} bind:value={k} oninput={schedulePreview} testid="selection-k" />
    {/if}
  {:else if mode === 'polygon'}
    <p class="muted" data-testid="polygon-hint">{app.polygonClosed ? `Closed with ${app.pins.length} pins: the voxels inside, along the view direction, are previewed.` : `Click pins in the view (${app.pins.length} so far); click the first pin again to close.`}</p>
    <div class="row">
      <button class="small" data-testid="polygon-draw" onclick={() => { app.clearPolygon(); app.setTool({ kind: 'polygon' }); }}>New polygon</button>
      <button class="small" data-testid="polygon-undo" onclick={() => { app.polygon.undo(); app.pins = [...app.polygon.pins]; app.polygonClosed = app.polygon.closed; }}>Undo pin</button>
    </div>
  {:else}
    <label class="field" title="The first selection"><span>A</span>
      <select bind:value={a} data-testid="selection-a" onchange={schedulePreview}><option value=""></option>{#each stored as s (s.name)}<option>{s.name}</option>{/each}</select></label>
    <label class="field" title="The second selection"><span>B</span>
      <select bind:value={b} data-testid="selection-b" onchange={schedulePreview}><option value=""></option>{#each stored as s (s.name)}<option>{s.name}</option>{/each}</select></label>
  {/if}

  <div class="readout" data-testid="selection-preview">
    {#if stats}
      <b data-testid="selection-count">{stats.voxel_count.toLocaleString()}</b> voxels · mean grey <b data-testid="selection-mean">{stats.mean_grey.toFixed(1)}</b>
    {:else}
      <span class="muted">no preview</span>
    {/if}
  </div>
  <label class="field" title="The name the selection is stored under"><span>Name</span><input type="text" bind:value={name} data-testid="selection-name" /></label>
  <label class="toggle" title="Overwrite a stored selection of this name"><input type="checkbox" bind:checked={replace} data-testid="selection-replace" /> replace</label>
  <button class="primary" data-testid="selection-save" onclick={save}>Save selection</button>

  <h3>Stored</h3>
  <ul class="list" data-testid="selection-list">
    {#each stored as s (s.name)}
      <li class:selected={shown === s.name}>
        <button class="link grow" data-testid={`selection-show-${s.name}`} title="Highlight in the view" onclick={() => show(s)}>{s.name}</button>
        <span class="muted">{s.stats?.voxel_count?.toLocaleString() ?? ''} · {s.stats?.mean_grey?.toFixed(1) ?? ''}</span>
        <button class="small danger" data-testid={`selection-delete-${s.name}`} title="Delete" onclick={() => remove(s)}>×</button>
      </li>
    {:else}
      <li class="muted">none</li>
    {/each}
  </ul>
</div>
