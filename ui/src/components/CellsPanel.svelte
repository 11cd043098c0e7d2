<script lang="ts">
  // Cells: the state's cell types (colour = type), place one with a click, or populate a
  // selection: a preview shows the count per type and the cells in their colours before anything
  // is stored. The stored cells are drawn as spheres of their radius.
  import type { App } from '../lib/app.svelte';
  import { populateCount, statePath, type PopulateAnswer, type SelectionInfo } from '../lib/api';
  import { typeCss } from '../lib/colour';
  import Param from './Param.svelte';

  let { app }: { app: App } = $props();
  let selection = $state('');
  let popType = $state('');
  let rules = $state('');
  let radius = $state<number | null>(null);
  let count = $state<number | null>(null);
  let seed = $state(1);
  let keep = $state(false);
  let selections = $state<SelectionInfo[]>([]);
  let preview = $state<PopulateAnswer | null>(null);
  let busy = $state(false);

  const cells = $derived(app.cells);

  async function loadSelections() {
    if (!app.state) return;
    const state = app.state;
    const s = await app.attempt(() => app.api.get<SelectionInfo[]>(statePath(state, '/selections')));
    selections = Array.isArray(s) ? s : [];
    if (!selections.some((x) => x.name === selection)) selection = selections[0]?.name ?? '';
  }

  $effect(() => {
    void app.state;
    void loadSelections();
  });

  // The selection to populate is the one highlighted in the view.
  $effect(() => {
    const name = selection;
    const state = app.state;
    if (!name || !state) return void app.scene?.setHighlight(null);
    void app.attempt(() => app.api.get<SelectionInfo>(statePath(state, `/selections/${encodeURIComponent(name)}`))).then((s) => {
      if (s && name === selection) app.scene?.setHighlight(s.voxels ?? []);
    });
  });
  $effect(() => {
    if (!app.cellTypes.some((t) => t.name === app.placeType) && app.cellTypes.length) app.placeType = app.cellTypes[0].name;
  });

  function populateBody(previewOnly: boolean): Record<string, unknown> | null {
    if (!selection) return null;
    const out: Record<string, unknown> = { selection, seed, keep, preview: previewOnly };
    if (rules.trim()) {
      try {
        out.rules = JSON.parse(rules);
      } catch (e) {
        app.toast(`The rules are not JSON: ${(e as Error).message}`, 'error');
        return null;
      }
    } else if (popType) out.type = popType;
    if (radius !== null && radius > 0) out.radius_um = radius;
    if (count !== null && count > 0) out.count = count;
    return out;
  }

  async function populate(previewOnly: boolean) {
    const req = populateBody(previewOnly);
    if (!req || !app.state) return app.toast('Choose a stored selection to populate (Landmarks → Selections)', 'error');
    const state = app.state;
    busy = true;
    const r = await app.attempt(async () => app.resultOf<PopulateAnswer>(await app.api.post(statePath(state, '/populate'), req)));
    busy = false;
    if (!r) return;
    if (previewOnly) {
      preview = r;
      const list = r.preview_cells ?? [];
      const types = r.cell_types ?? [];
      const index = (t: string) => (types.length ? Math.max(0, types.findIndex((x) => x.name === t)) : app.typeIndex(t));
      const size = types[0]?.radius_um ?? app.cellTypes[0]?.radius_um ?? 5;
      app.scene?.setPreviewCells(list.map((c) => ({ position_um: c.position_um, typeIndex: index(c.type) })), size);
    } else {
      preview = null;
      app.scene?.setPreviewCells([], 1);
      app.toast(`Placed ${populateCount(r)} cells`);
      // A populate stores the types it used: the legend and the colours need them.
      await app.loadCellTypes();
      await app.loadCells();
    }
  }

  async function removeAll() {
    if (!app.state) return;
    const state = app.state;
    const r = await app.attempt(() => app.api.post<{ removed: number }>(statePath(state, '/cells/remove'), { all: true }));
    if (r) {
      app.toast(`Removed ${r.removed} cells`);
      await app.loadCells();
    }
  }

  const placing = $derived(app.tool.kind === 'place-cell');
  const perType = $derived(Object.entries(cells.reduce<Record<string, number>>((m, c) => ((m[c.type] = (m[c.type] ?? 0) + 1), m), {})));
</script>

<div class="panel" data-testid="panel-cells">
  <h2>Cells</h2>
  <h3>Types</h3>
  <ul class="list" data-testid="cell-types">
    {#each app.cellTypes as t, i (t.name)}
      <li><span class="swatch" style:background={typeCss(i)}></span><span class="grow">{t.name}</span><span class="muted" title="Cell radius (µm) and particles per cell">{t.radius_um} µm · {t.particles} p</span></li>
    {:else}
      <li class="muted">No cell types for this state.</li>
    {/each}
  </ul>

  <h3>Place by click</h3>
  <div class="row">
    <select bind:value={app.placeType} data-testid="cell-place-type" title="The type of the cell a click places" onchange={() => placing && app.setTool({ kind: 'place-cell', type: app.placeType })}>
      {#each app.cellTypes as t (t.name)}<option>{t.name}</option>{/each}
    </select>
    <button class:primary={placing} data-testid="cell-place-tool" disabled={!app.placeType} title="Click voxels in the view to place cells (C)"
      onclick={() => app.setTool(placing ? { kind: 'none' } : { kind: 'place-cell', type: app.placeType })}>{placing ? 'Placing… (Esc)' : 'Place by click'}</button>
  </div>

  <h3>Populate a selection</h3>
  <label class="field" title="A stored selection (Landmarks → Selections)"><span>Selection</span>
    <select bind:value={selection} data-testid="populate-selection">{#each selections as s (s.name)}<option>{s.name}</option>{/each}</select></label>
  <label class="field" title="One type for every cell; leave empty to use the rules below or the state's default rules"><span>Type</span>
    <select bind:value={popType} data-testid="populate-type"><option value="">(by rules)</option>{#each app.cellTypes as t (t.name)}<option>{t.name}</option>{/each}</select></label>
  <label class="field" title="Grey-value rules as JSON (the format of `boodle populate --rules`): cell_types, ranges of min_grey/max_grey per type, default"><span>Rules (JSON, optional)</span>
    <textarea rows="3" bind:value={rules} data-testid="populate-rules" placeholder={'{"ranges": [{"type": "a", "max_grey": 120}], "default": "b"}'}></textarea></label>
  <Param label="Cell radius" unit="µm" tip="Gather radius of each cell: voxels within it form the cell (empty: the type's radius)" min={1} step={0.5} slider={false} bind:value={radius} testid="populate-radius" />
  <Param label="Count" unit="cells" tip="At most this many cells (empty: fill the selection)" min={1} step={1} slider={false} bind:value={count} testid="populate-count" />
  <Param label="Seed" unit="" tip="Random seed of the seed-voxel order (same seed, same cells)" min={0} step={1} slider={false} bind:value={seed} testid="populate-seed" />
  <label class="toggle" title="Keep the cells already in the state instead of replacing those of this selection"><input type="checkbox" bind:checked={keep} data-testid="populate-keep" /> keep existing cells</label>
  <div class="row">
    <button data-testid="populate-preview" disabled={busy} onclick={() => populate(true)} title="Show what would be placed, storing nothing">Preview</button>
    <button class="primary" data-testid="populate-run" disabled={busy} onclick={() => populate(false)}>Place cells</button>
  </div>
  {#if preview}
    <div class="readout" data-testid="populate-preview-result">
      <b>{populateCount(preview)}</b> cells{preview.expected_cells ? ` (expected ${preview.expected_cells})` : ''}
      <ul class="list">
        {#each Object.entries(preview.per_type ?? {}) as [t, n] (t)}
          <li><span class="swatch" style:background={typeCss(app.typeIndex(t))}></span><span class="grow">{t}</span><b>{n}</b></li>
        {/each}
      </ul>
    </div>
  {/if}

  <h3>In this state: {cells.length} cells</h3>
  <ul class="list" data-testid="cell-counts">
    {#each perType as [t, n] (t)}<li><span class="swatch" style:background={typeCss(app.typeIndex(t))}></span><span class="grow">{t}</span><b>{n}</b></li>{/each}
  </ul>
  <button class="danger" data-testid="cells-remove-all" disabled={!cells.length} onclick={removeAll}>Remove all cells</button>
</div>
