<script lang="ts">
  // The 3D view: the three.js canvas, its toolbar (threshold, layers), the polygon overlay and the
  // pick readout. A click is a press and release within a few pixels; anything longer orbits.
  import { onMount } from 'svelte';
  import type { App } from '../lib/app.svelte';
  import { Scene3D, measureRequested } from '../lib/scene3d';
  import Param from './Param.svelte';

  let { app }: { app: App } = $props();
  let host: HTMLDivElement;
  let down: { x: number; y: number } | null = null;
  let overlay = $state<{ x: number; y: number }[]>([]);

  onMount(() => {
    const scene = new Scene3D(host, measureRequested(window.location.search));
    app.scene = scene;
    scene.onCameraChange = () => {
      app.cameraMoved();
      refreshOverlay();
    };
    return () => {
      app.scene = null;
      scene.dispose();
    };
  });

  function refreshOverlay() {
    const scene = app.scene;
    if (!scene) return;
    const rect = scene.renderer.domElement.getBoundingClientRect();
    overlay = app.pins.map((p) => {
      const s = scene.toScreen(p.world);
      return { x: s.x - rect.left, y: s.y - rect.top };
    });
  }

  $effect(() => {
    void app.pins;
    refreshOverlay();
  });

  // A press on a landmark's sphere drags it (the orbit stays still); the drop picks its voxel.
  let dragging = $state<number | null>(null);

  function pointerdown(e: PointerEvent) {
    if (e.button !== 0) return;
    down = { x: e.clientX, y: e.clientY };
    const id = app.tool.kind === 'none' || app.tool.kind === 'add-landmark' ? app.scene?.landmarkAt(e.clientX, e.clientY) ?? null : null;
    if (id !== null && app.scene) {
      dragging = id;
      app.scene.controls.enabled = false;
      (e.currentTarget as HTMLElement).setPointerCapture(e.pointerId);
    }
  }
  function pointermove(e: PointerEvent) {
    if (dragging === null || !app.scene) return;
    app.scene.previewLandmark(dragging, app.scene.pointOnViewPlane(e.clientX, e.clientY));
  }
  function pointerup(e: PointerEvent) {
    if (e.button !== 0 || !down) return;
    const moved = Math.hypot(e.clientX - down.x, e.clientY - down.y);
    down = null;
    if (dragging !== null) {
      const id = dragging;
      dragging = null;
      if (app.scene) app.scene.controls.enabled = true;
      if (moved > 4) return void app.dropLandmark(id, e.clientX, e.clientY);
    }
    if (moved <= 4) void app.viewClick(e.clientX, e.clientY);
  }

  const toolHint = $derived(
    {
      none: '',
      'add-landmark': 'Click the voxels or the surface to add a landmark (Esc to stop)',
      'move-landmark': 'Click where the landmark should go (Esc to cancel)',
      polygon: app.polygonClosed ? 'Polygon closed: see the Selections panel' : 'Click pins around the area; click the first pin again to close (Esc to drop)',
      'place-cell': 'Click a voxel to place a cell there (Esc to stop)',
    }[app.tool.kind],
  );
</script>

<section class="view" data-testid="view">
  <div class="view-canvas" class:tool={app.tool.kind !== 'none'} class:dragging={dragging !== null} bind:this={host} onpointerdowncapture={pointerdown} onpointermove={pointermove} onpointerup={pointerup} role="application" aria-label="3D view"></div>

  <svg class="view-overlay" aria-hidden="true">
    {#if overlay.length}
      <polyline points={[...overlay, ...(app.polygonClosed ? [overlay[0]] : [])].map((p) => `${p.x},${p.y}`).join(' ')} class="pin-line" />
      {#each overlay as p, i (i)}
        <circle cx={p.x} cy={p.y} r={i === 0 ? 7 : 4} class="pin" class:first={i === 0} />
      {/each}
    {/if}
  </svg>

  <div class="view-toolbar">
    {#if app.cloudInfo}
      <Param label="Threshold" unit="grey" tip="Hide voxels whose grey value is below this" testid="view-threshold"
        min={Math.floor(app.greyRange[0])} max={Math.ceil(app.greyRange[1])} step={Math.max(0.01, (app.greyRange[1] - app.greyRange[0]) / 200)}
        value={app.threshold} oninput={(v) => app.setThreshold(v)} />
    {/if}
    <Param label="Opacity" unit="" tip="Opacity of the voxels: lower it to see the cells inside" min={0.05} max={1} step={0.05} slider={true}
      value={app.cloudOpacity} oninput={(v) => app.setCloudOpacity(v)} testid="view-opacity" />
    {#each Object.keys(app.layers) as layer (layer)}
      <label class="toggle" title={`Show or hide the ${layer} layer`}>
        <input type="checkbox" checked={app.layers[layer as keyof App['layers']]} data-testid={`layer-${layer}`}
          onchange={() => app.toggleLayer(layer as keyof App['layers'])} />{layer}
      </label>
    {/each}
    <button class="small" data-testid="view-fit" title="Fit the view to the voxels (F)" onclick={() => app.scene?.fit()}>Fit</button>
  </div>

  {#if toolHint}<div class="view-hint" data-testid="view-hint">{toolHint}</div>{/if}

  {#if app.loading}
    <div class="view-loading" data-testid="view-loading">
      <div>{app.loading.label}</div>
      <div class="bar"><div class="fill" style:width={`${Math.round(app.loading.fraction * 100)}%`}></div></div>
    </div>
  {/if}

  <div class="view-status" data-testid="view-status">
    {#if app.state}<span>{app.state.series} #{app.state.index}</span>{/if}
    {#if app.cloudInfo}<span title="Points drawn / voxels of the state (every stride-th voxel is drawn)">{app.cloudInfo.count.toLocaleString()} of {app.cloudInfo.total.toLocaleString()} voxels{app.cloudInfo.stride > 1 ? ` (1 in ${app.cloudInfo.stride})` : ''}</span>{/if}
    {#if app.lastPick?.hit}
      <span data-testid="pick-readout">voxel {app.lastPick.voxel} · grey {app.lastPick.grey.toFixed(1)} · ({app.lastPick.position_um.map((v) => v.toFixed(0)).join(', ')}) µm</span>
    {/if}
    <span class="conn" class:on={app.connected} data-testid="stream-status" title="The live stream of job progress and simulation frames">{app.connected ? 'live' : 'reconnecting…'}</span>
  </div>
</section>
