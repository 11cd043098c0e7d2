<script lang="ts">
  // Landmarks: the state's sets, import a file, add by clicking the view, rename, move, delete,
  // show or hide, each with undo/redo (buttons and Ctrl+Z / Ctrl+Shift+Z). The Selections
  // sub-panel turns landmarks (or a drawn polygon) into voxel selections.
  import type { App } from '../lib/app.svelte';
  import { landmarkPosition, statePath } from '../lib/api';
  import FolderBrowser from './FolderBrowser.svelte';
  import SelectionsPanel from './SelectionsPanel.svelte';

  let { app }: { app: App } = $props();
  let tab = $state<'landmarks' | 'selections'>('landmarks');
  let newSet = $state('');
  let importPath = $state('');
  let importReplace = $state(false);
  let browsing = $state(false);
  let renaming = $state<number | null>(null);
  let renameText = $state('');

  async function importFile() {
    if (!app.state || !importPath) return app.toast('Choose a landmark file first', 'error');
    const state = app.state;
    const r = await app.attempt(() =>
      app.api.post<{ warnings?: string[] }>(statePath(state, `/landmarks/${encodeURIComponent(app.landmarkSet)}/import`), { path: importPath, replace: importReplace }),
    );
    if (!r) return;
    for (const w of r.warnings ?? []) app.toast(w, 'info');
    await app.loadLandmarks(true);
  }

  function toggleSelected(id: number) {
    app.selectedLandmarks = app.selectedLandmarks.includes(id) ? app.selectedLandmarks.filter((x) => x !== id) : [...app.selectedLandmarks, id];
    app.redrawLandmarks();
  }

  async function rename(id: number) {
    if (renameText.trim()) await app.editLandmark({ op: 'rename', id, new_label: renameText.trim() });
    renaming = null;
  }

  const adding = $derived(app.tool.kind === 'add-landmark');
</script>

<div class="panel" data-testid="panel-landmarks">
  <div class="subtabs">
    <button class:active={tab === 'landmarks'} data-testid="subtab-landmarks" onclick={() => (tab = 'landmarks')}>Landmarks</button>
    <button class:active={tab === 'selections'} data-testid="subtab-selections" onclick={() => (tab = 'selections')}>Selections</button>
  </div>

  {#if tab === 'selections'}
    <SelectionsPanel {app} />
  {:else}
    <label class="field" title="Landmark sets of this state; a new set is created by its first landmark">
      <span>Set</span>
      <span class="row">
        <select value={app.landmarkSet} data-testid="landmark-set" onchange={(e) => app.chooseSet((e.target as HTMLSelectElement).value)}>
          {#each app.landmarkSets as s (s.name)}<option value={s.name}>{s.name} ({s.landmarks})</option>{/each}
          {#if !app.landmarkSets.some((s) => s.name === app.landmarkSet)}<option value={app.landmarkSet}>{app.landmarkSet} (new)</option>{/if}
        </select>
        <input type="text" placeholder="new set" bind:value={newSet} data-testid="landmark-new-set" />
        <button class="small" data-testid="landmark-new-set-go" disabled={!newSet.trim()} onclick={() => { app.chooseSet(newSet.trim()); newSet = ''; }} title="Start a new set (stored with its first landmark)">New</button>
      </span>
    </label>

    <div class="row">
      <button class:primary={adding} data-testid="landmark-add-tool" title="Click the view to add landmarks (A)" onclick={() => app.setTool(adding ? { kind: 'none' } : { kind: 'add-landmark' })}>{adding ? 'Adding… (Esc)' : 'Add by click'}</button>
      <button data-testid="landmark-undo" disabled={app.undoDepth === 0} title="Undo the last edit (Ctrl+Z)" onclick={() => app.undo()}>↶ Undo ({app.undoDepth})</button>
      <button data-testid="landmark-redo" disabled={app.redoDepth === 0} title="Redo (Ctrl+Shift+Z)" onclick={() => app.redo()}>↷ Redo ({app.redoDepth})</button>
    </div>
    <div class="row">
      <button class="small" data-testid="landmark-show-all" onclick={() => app.editLandmark({ op: 'show', all: true })} title="Show every landmark of the set">Show all</button>
      <button class="small" data-testid="landmark-hide-all" onclick={() => app.editLandmark({ op: 'hide', all: true })} title="Hide every landmark of the set">Hide all</button>
    </div>

    <ul class="list" data-testid="landmark-list">
      {#each app.landmarks as l (l.id)}
        {@const p = landmarkPosition(l)}
        <li class:selected={app.selectedLandmarks.includes(l.id)} data-testid={`landmark-${l.id}`}>
          <input type="checkbox" checked={app.selectedLandmarks.includes(l.id)} onchange={() => toggleSelected(l.id)} data-testid={`landmark-select-${l.id}`} title="Use this landmark for selections" />
          {#if renaming === l.id}
            <input type="text" bind:value={renameText} data-testid={`landmark-rename-input-${l.id}`} onkeydown={(e) => { if (e.key === 'Enter') rename(l.id); if (e.key === 'Escape') renaming = null; }} />
            <button class="small" data-testid={`landmark-rename-ok-${l.id}`} onclick={() => rename(l.id)}>OK</button>
          {:else}
            <button class="link grow" data-testid={`landmark-rename-${l.id}`} title={p ? `(${p.map((v) => v.toFixed(1)).join(', ')}) µm — click to rename` : 'click to rename'} onclick={() => { renaming = l.id; renameText = l.label; }}>{l.label}</button>
          {/if}
          <button class="small" data-testid={`landmark-visible-${l.id}`} title={l.visible ? 'Hide' : 'Show'} onclick={() => app.editLandmark({ op: l.visible ? 'hide' : 'show', id: l.id })}>{l.visible ? 'hide' : 'show'}</button>
          <button class="small" data-testid={`landmark-move-${l.id}`} title="Move: click the new place in the view" onclick={() => app.setTool({ kind: 'move-landmark', id: l.id })}>move</button>
          <button class="small danger" data-testid={`landmark-delete-${l.id}`} title="Delete (undo brings it back)" onclick={() => app.editLandmark({ op: 'remove', id: l.id })}>×</button>
        </li>
      {:else}
        <li class="muted">No landmarks in this set: add by clicking, or import a file.</li>
      {/each}
    </ul>

    <h3>Import a landmark file</h3>
    <label class="field" title="A landmark file (CSV, JSON, 3D Slicer .fcsv/.mrk.json) under the allowed roots">
      <span>File</span>
      <span class="row">
        <input type="text" bind:value={importPath} data-testid="landmark-import-path" />
        <button class="small" data-testid="landmark-import-browse" onclick={() => (browsing = !browsing)}>Browse…</button>
      </span>
    </label>
    {#if browsing}
      <FolderBrowser {app} start={importPath} testid="landmark-browser" onclose={() => (browsing = false)} onpick={(p) => { importPath = p; browsing = false; }} />
    {/if}
    <label class="toggle" title="Replace the set's landmarks instead of adding to them"><input type="checkbox" bind:checked={importReplace} data-testid="landmark-import-replace" /> replace the set</label>
    <button data-testid="landmark-import-run" onclick={importFile}>Import landmarks</button>
  {/if}
</div>
