<script lang="ts">
  // Optimise: choose an experiment (its targets), run, pause (= cancel the job) and resume the GA;
  // the best and mean fitness per generation live; a gallery of the current generation's genomes,
  // each with a rating (0–1) that weighs into the next breeding; and the paper's Fig. 8 view of the
  // best phenotype's hull against the target hull with the shortest-distance segments.
  import type { App } from '../lib/app.svelte';
  import { ApiError, type BestTarget, type RunStarted } from '../lib/api';
  import FolderBrowser from './FolderBrowser.svelte';
  import GenomeThumb from './GenomeThumb.svelte';
  import Param from './Param.svelte';
  import Plot from './Plot.svelte';

  let { app }: { app: App } = $props();
  const opt = $derived(app.opt);
  let experiment = $state('');
  let name = $state('run-1');
  let generations = $state<number | null>(null);
  let population = $state<number | null>(null);
  let particles = $state<number | null>(null);
  let replace = $state(false);
  let browsing = $state(false);
  let ratings = $state<Record<number, number>>({});
  let best = $state<BestTarget[] | null>(null);
  let target = $state(0);

  $effect(() => {
    void opt.run;
    if (opt.run) void app.attempt(() => opt.load());
  });

  async function follow(job: RunStarted | undefined) {
    if (!job) return;
    if (job.run) opt.run = job.run;
    opt.jobId = job.job;
    app.saver.change({ run: opt.run });
    // A paused run's job ends cancelled: that is the pause, not an error.
    let paused = false;
    const r = await app.finishJob(job.job).catch((e) => {
      if (e instanceof ApiError && e.code === 'cancelled') paused = true;
      else app.error(e);
      return undefined;
    });
    opt.jobId = null;
    await app.attempt(() => opt.listRuns());
    await app.attempt(() => opt.load());
    if (r) app.toast(`Run ${opt.run} finished`);
    else if (paused) app.toast(`Run ${opt.run} paused after generation ${opt.current()?.generation ?? '–'}: rate the genomes, then Resume`);
  }

  async function run() {
    if (!experiment) return app.toast('Choose an experiment file first', 'error');
    const body: Record<string, unknown> = { experiment, name, replace };
    if (generations) body.generations = generations;
    if (population) body.population = population;
    if (particles) body.particles = particles;
    opt.run = name;
    opt.points = [];
    await follow(await app.attempt(() => app.api.post<RunStarted>('/api/v1/runs', body)));
  }

  /** POST /runs/{name}/pause: the run stops after the generation in progress; its job ends cancelled. */
  async function pause() {
    if (opt.run) await app.attempt(() => app.api.post(`/api/v1/runs/${encodeURIComponent(opt.run)}/pause`));
  }

  async function resume() {
    if (!opt.run) return;
    await follow(await app.attempt(() => app.api.post<RunStarted>(`/api/v1/runs/${encodeURIComponent(opt.run)}/resume`)));
  }

  async function sendRatings() {
    const g = opt.current();
    if (!g) return;
    const list = Object.entries(ratings).map(([genome, rating]) => ({ genome: Number(genome), rating }));
    const r = await app.attempt(() => app.api.post(`/api/v1/runs/${encodeURIComponent(opt.run)}/ratings`, { generation: g.generation, ratings: list }));
    if (r) app.toast(`Sent ${list.length} rating(s) for generation ${g.generation}`);
  }

  async function showBest() {
    const r = await app.attempt(() => app.api.get<{ targets: BestTarget[] }>(`/api/v1/runs/${encodeURIComponent(opt.run)}/best`));
    if (!r) return;
    best = r.targets ?? [];
    target = Math.max(0, best.length - 1);
    app.seeInside();
    app.scene?.setFig8(best[target] ?? null);
  }

  const current = $derived(opt.current());
  const targets = $derived(opt.detail?.experiment?.targets ?? []);
  const cols = $derived(opt.columns());
  const targetPlot = $derived(opt.targetPlot());
  const running = $derived(opt.jobId !== null);
</script>

<div class="panel" data-testid="panel-optimise">
  <h2>Optimise</h2>
  <label class="field" title="An experiment file (JSON) under the allowed roots: the targets, the genes and the GA settings"><span>Experiment</span>
    <span class="row"><input type="text" bind:value={experiment} data-testid="opt-experiment" /><button class="small" data-testid="opt-browse" onclick={() => (browsing = !browsing)}>Browse…</button></span></label>
  {#if browsing}
    <FolderBrowser {app} start={experiment} testid="opt-browser" onclose={() => (browsing = false)} onpick={(p) => { experiment = p; browsing = false; }} />
  {/if}
  <label class="field" title="The name the run is stored under"><span>Run name</span><input type="text" bind:value={name} data-testid="opt-name" /></label>
  <Param label="Generations" unit="" tip="Generations to breed (empty: the experiment's)" min={1} step={1} slider={false} bind:value={generations} testid="opt-generations" />
  <Param label="Population" unit="genomes" tip="Genomes per generation (empty: the experiment's)" min={2} step={1} slider={false} bind:value={population} testid="opt-population" />
  <Param label="Particles" unit="per cell" tip="Particles per cell in the evaluations (empty: the experiment's; fewer is faster)" min={1} step={1} slider={false} bind:value={particles} testid="opt-particles" />
  <label class="toggle" title="Overwrite a stored run of this name"><input type="checkbox" bind:checked={replace} data-testid="opt-replace" /> replace</label>
  <div class="row controls">
    <button class="primary" data-testid="opt-run" disabled={running} onclick={run}>▶ Run</button>
    <button data-testid="opt-pause" disabled={!running} onclick={pause} title="Pause after the current generation (resume later)">Pause</button>
    <button data-testid="opt-resume" disabled={running || !opt.run} onclick={resume}>Resume</button>
  </div>
  <label class="field" title="Stored runs of this project"><span>Run</span>
    <select bind:value={opt.run} data-testid="opt-run-select" onfocus={() => app.attempt(() => opt.listRuns())}>
      {#if opt.run && !opt.runs.some((r) => r.name === opt.run)}<option>{opt.run}</option>{/if}
      {#each opt.runs as r (r.name)}<option value={r.name}>{r.name} ({r.status}, {r.generations_done} gen.)</option>{/each}
    </select></label>

  <Plot title="Fitness per generation" xLabel="generation" series={[{ label: 'best', colour: '#7fd17f' }, { label: 'mean', colour: '#6fa8ff' }]} data={cols} testid="opt-plot-fitness" />
  {#if targetPlot.series.length && targetPlot.data[0].length}
    {#key targetPlot.series.map((s) => s.label).join()}
      <Plot title="Cells of the best genome against the targets" xLabel="generation" series={targetPlot.series} data={targetPlot.data} testid="opt-plot-targets" />
    {/key}
  {/if}
  {#if targets.length && current?.genomes?.length}
    <p class="muted" data-testid="opt-targets">Cells of the best genome against the targets:
      {#each targets as t, i (i)}{@const g = current.genomes[current.best ?? 0]}<span class="badge">t={t.time_s}s: {g?.targets?.[i]?.cells ?? '?'} / {t.cells ?? '?'}</span>{/each}</p>
  {/if}

  {#if current}
    <h3>Generation {current.generation}: rate the genomes</h3>
    <div class="gallery" data-testid="opt-gallery">
      {#each current.genomes ?? [] as g, i (i)}
        <div class="genome" class:best={i === current.best} data-testid={`opt-genome-${i}`}>
          <GenomeThumb {opt} generation={current.generation} genome={i} {running} testid={`opt-thumb-${i}`} />
          <div><b>#{i}</b> fitness {g.fitness.toFixed(3)}</div>
          <div class="muted">{(g.targets ?? []).map((t) => `${t.cells}`).join(' → ')} cells</div>
          <label title="Your rating of this phenotype, 0 (poor) to 1 (good); weighed into the next breeding">
            <input type="range" min="0" max="1" step="0.1" value={ratings[i] ?? g.rating ?? 0.5} data-testid={`opt-rating-${i}`}
              oninput={(e) => (ratings = { ...ratings, [i]: Number((e.target as HTMLInputElement).value) })} />
            {(ratings[i] ?? g.rating ?? 0.5).toFixed(1)}
          </label>
        </div>
      {/each}
    </div>
    <button data-testid="opt-send-ratings" disabled={!Object.keys(ratings).length} onclick={sendRatings}>Send ratings</button>
  {/if}

  <h3>Best phenotype against the targets (Fig. 8)</h3>
  <button data-testid="opt-show-best" disabled={!opt.run} onclick={showBest} title="The best phenotype's hull (purple), the target hull (red) and the shortest distances (green) in the 3D view">Show in the view</button>
  {#if best}
    {#if best.length}
      <div class="modes">
        {#each best as t, i (i)}
          <button class:active={target === i} data-testid={`opt-best-target-${i}`} onclick={() => { target = i; app.scene?.setFig8(t); }}>t = {t.time_s} s</button>
        {/each}
      </div>
      <p class="readout" data-testid="opt-best-readout" data-segments={best[target].segments.length}>F {best[target].F.toFixed(3)} · d {best[target].d.toFixed(1)} µm · {best[target].cells} cells · {best[target].segments.length} segments</p>
    {/if}
    <button class="small" data-testid="opt-hide-best" onclick={() => { best = null; app.scene?.setFig8(null); }}>Hide</button>
  {/if}
</div>
