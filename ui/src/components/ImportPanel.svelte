<script lang="ts">
  // Import (the paper's Fig. 4): a path with a folder browser, the downsampling rate 1.2–2.2, the
  // series and index, the time in hours. The import runs as a job: progress per pipeline stage,
  // then a "cached" badge when the pre-processed scan was reused.
  import type { App } from '../lib/app.svelte';
  import type { JobStarted, JobStatus } from '../lib/api';
  import FolderBrowser from './FolderBrowser.svelte';
  import Param from './Param.svelte';

  let { app }: { app: App } = $props();
  let path = $state('');
  let downsample = $state(1.6);
  let series = $state('series');
  let seriesTouched = false;
  // The open state's series until the user types another.
  $effect(() => {
    if (!seriesTouched && app.state) series = app.state.series;
  });
  let index = $state(0);
  let timeH = $state<number | null>(null);
  let label = $state('');
  let replace = $state(false);
  // Segmentation (the pipeline's filter and segment stages; empty: the CLI's defaults).
  let filter = $state<'median' | 'curvature-flow' | 'none'>('median');
  let tissueClasses = $state<number | null>(1);
  let thresholds = $state('');
  let minComponent = $state<number | null>(64);
  let browsing = $state(false);
  let jobId = $state<string | null>(null);
  let stages = $state<string[]>([]);
  let result = $state<{ cached?: boolean; kept_voxels?: number; seconds?: number; series?: string; index?: number } | null>(null);

  const job = $derived(jobId ? app.jobs.find((j) => j.id === jobId) ?? null : null);

  $effect(() => {
    const s = job?.stage;
    if (s && !stages.includes(s)) stages = [...stages, s];
  });

  // The next free index of the series, so a second import does not collide by default.
  function nextIndex(name: string): number {
    const s = app.project?.catalogue?.series.find((x) => x.name === name);
    return s && s.states.length ? Math.max(...s.states.map((x) => x.index)) + 1 : 0;
  }
  $effect(() => {
    index = nextIndex(series);
  });

  async function run() {
    if (!path) return app.toast('Choose the scan first (a DICOM folder or a volume file)', 'error');
    stages = [];
    result = null;
    const body: Record<string, unknown> = { path, series, index, downsample, replace };
    if (timeH !== null && Number.isFinite(timeH)) body.time_h = timeH;
    if (label) body.label = label;
    const seg = segmentation();
    if (typeof seg === 'string') return app.toast(seg, 'error');
    Object.assign(body, seg);
    const started = await app.attempt(() => app.api.post<JobStarted>('/api/v1/import', body));
    if (!started) return;
    jobId = started.job;
    const r = await app.attempt(() => app.finishJob<typeof result>(started.job));
    if (!r) return;
    result = r;
    await app.refreshProject();
    await app.openState({ series: r.series ?? series, index: r.index ?? index });
  }

  /** The segmentation fields of the request, or what is wrong with the thresholds. */
  function segmentation(): Record<string, unknown> | string {
    const out: Record<string, unknown> = { filter };
    if (tissueClasses !== null) out.tissue_classes = tissueClasses;
    if (minComponent !== null) out.min_component_voxels = minComponent;
    const parts = thresholds.split(/[,\s]+/).filter((x) => x);
    if (parts.length) {
      const values = parts.map(Number);
      if (values.some((v) => !Number.isFinite(v))) return `Thresholds: "${thresholds}" is not a list of grey values (e.g. 900, 1900)`;
      out.thresholds = values;
    }
    return out;
  }

  const done = (s: string) => job && (job.state !== 'running' || (stages.indexOf(s) < stages.length - 1));
  const status = (j: JobStatus | null) => (j ? j.state : '');
</script>

<div class="panel" data-testid="panel-import">
  <h2>Import a scan</h2>
  <label class="field" title="A DICOM folder, or a NRRD, NIfTI, MetaImage or TIFF file, under the server's allowed roots">
    <span>Path</span>
    <span class="row">
      <input type="text" bind:value={path} placeholder="/data/scan" data-testid="import-path" />
      <button class="small" data-testid="import-browse" onclick={() => (browsing = !browsing)} title="Browse the allowed folders">Browse…</button>
    </span>
  </label>
  {#if browsing}
    <FolderBrowser {app} start={path} testid="import-browser" onclose={() => (browsing = false)} onpick={(p) => { path = p; browsing = false; }} />
  {/if}
  <Param label="Downsampling" unit="×" tip="Rate of down-sampling of the voxels: 1.2 keeps the most detail, 2.2 the fewest voxels" min={1.2} max={2.2} step={0.1} bind:value={downsample} testid="import-downsample" />
  <label class="field" title="The import series (the paper's project name: one time series of scans; text, no unit)">
    <span>Series</span><input type="text" bind:value={series} oninput={() => (seriesTouched = true)} data-testid="import-series" />
  </label>
  <Param label="Index" unit="" tip="Order of this scan within the series (0 is the first)" min={0} step={1} slider={false} bind:value={index} testid="import-index" />
  <Param label="Time" unit="h" tip="Age of the specimen at the scan, in hours (optional)" min={0} step={0.5} slider={false} bind:value={timeH} testid="import-time" />
  <label class="field" title="A free label shown in the time series (optional text, no unit)">
    <span>Label</span><input type="text" bind:value={label} data-testid="import-label" />
  </label>
  <details class="advanced" data-testid="import-segmentation">
    <summary title="How the scan's tissue is told from its background (the pipeline's filter, segment and components stages)">Segmentation</summary>
    <label class="field" title="Noise filter on the grey values before segmenting: median (radius 1 voxel), curvature flow (3 iterations) or none">
      <span>Noise filter</span>
      <select bind:value={filter} data-testid="import-filter">
        <option value="median">median</option><option value="curvature-flow">curvature flow</option><option value="none">none</option>
      </select>
    </label>
    <Param label="Tissue classes" unit="classes" tip="Tissue classes above the background that Otsu's method separates (1 … 4); ignored when thresholds are given" min={1} max={4} step={1} slider={false} bind:value={tissueClasses} testid="import-classes" />
    <label class="field" title="Ascending grey thresholds (unit: the scan's grey value, e.g. HU for CT), comma-separated; empty: Otsu's method finds them">
      <span>Thresholds (grey)</span><input type="text" bind:value={thresholds} placeholder="Otsu" data-testid="import-thresholds" />
    </label>
    <Param label="Smallest piece" unit="voxels" tip="Connected tissue pieces smaller than this (in full-resolution voxels) are removed as speckles" min={0} step={1} slider={false} bind:value={minComponent} testid="import-min-component" />
  </details>
  <label class="toggle" title="Replace a state that already has this series and index">
    <input type="checkbox" bind:checked={replace} data-testid="import-replace" /> replace an existing state
  </label>
  <button class="primary" data-testid="import-run" disabled={job?.state === 'running'} onclick={run}>Import</button>

  {#if job}
    <ol class="stages" data-testid="import-stages" data-state={status(job)}>
      {#each stages as s (s)}
        <li class:done={done(s)}>{s}{#if !done(s) && job.state === 'running'} — {Math.round(job.fraction * 100)} %{/if}</li>
      {/each}
    </ol>
    <div class="bar"><div class="fill" style:width={`${Math.round((job.state === 'running' ? job.fraction : 1) * 100)}%`}></div></div>
  {/if}
  {#if result}
    <p data-testid="import-result">
      {#if result.cached}<span class="badge cached" data-testid="import-cached" title="The pre-processed scan was reused: the pipeline did not run again">cached</span>{/if}
      {result.kept_voxels?.toLocaleString() ?? '?'} voxels{result.seconds !== undefined ? ` in ${result.seconds.toFixed(1)} s` : ''}
    </p>
  {/if}
</div>
