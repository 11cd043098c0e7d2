<script lang="ts">
  // Simulate: create the session's simulation from the open state, start, pause, step, stop, set
  // the speed, colour the particles by type, stress (white → red, Fig. 3) or morphogen field, and
  // watch the cell count and stress over time.
  import type { App } from '../lib/app.svelte';
  import type { SimulationStatus } from '../lib/api';
  import type { ColourMode } from '../lib/colour';
  import Param from './Param.svelte';
  import Plot from './Plot.svelte';

  let { app }: { app: App } = $props();
  const sim = $derived(app.sim);
  let scene = $state('');
  let collider = $state(true);
  let seed = $state(1);
  let threads = $state<number | null>(null);
  let steps = $state(100);
  let rate = $state(60);
  let fastest = $state(true);
  let frameEvery = $state(1);
  let quantise = $state(false);

  async function call(path: string, body: unknown = {}) {
    const r = await app.attempt(async () => app.resultOf<SimulationStatus>(await app.api.post(`/api/v1/simulation${path}`, body)));
    if (r && typeof r === 'object' && 'status' in r) sim.status = { ...sim.status, ...r };
  }

  async function create() {
    if (!app.state) return app.toast('Open a state first', 'error');
    const body: Record<string, unknown> = { state: app.state, tissue_collider: collider, seed };
    if (scene.trim()) body.scene = scene.trim();
    if (threads) body.threads = threads;
    if (quantise) body.quantise = true;
    sim.history = [];
    await call('', body);
    await app.attempt(() => sim.refresh());
  }

  async function speed() {
    await app.attempt(() => app.api.put('/api/v1/simulation/speed', { steps_per_s: fastest ? null : rate, frame_every: frameEvery }));
  }

  const st = $derived(sim.status.status);
  const cols = $derived(sim.columns());
</script>

<div class="panel" data-testid="panel-simulate">
  <h2>Simulate</h2>
  <label class="field" title="A scene file (JSON) under the allowed roots; empty: the built-in tissue scene the CLI uses"><span>Scene (optional)</span>
    <input type="text" bind:value={scene} data-testid="sim-scene" placeholder="built-in tissue scene" /></label>
  <label class="toggle" title="Cells collide with the tissue's surface"><input type="checkbox" bind:checked={collider} data-testid="sim-collider" /> tissue collider</label>
  <Param label="Seed" unit="" tip="Random seed of the simulation (same seed, same run)" min={0} step={1} slider={false} bind:value={seed} testid="sim-seed" />
  <Param label="Threads" unit="" tip="Worker threads (empty: the server's default); results do not depend on it" min={1} step={1} slider={false} bind:value={threads} testid="sim-threads" />
  <label class="toggle" title="Stream positions as 16-bit integers over the particles' bounding box (half the bytes per frame; the error is at most half a step of extent / 65535 µm per axis)"><input type="checkbox" bind:checked={quantise} data-testid="sim-quantise" /> quantised frames (u16)</label>
  <button class="primary" data-testid="sim-create" onclick={create} title="Build the simulation from the open state's cells (replaces the session's simulation)">Create from this state</button>

  <div class="row controls">
    <button data-testid="sim-start" disabled={st === 'none' || st === 'running' || st === 'finished'} onclick={() => call('/start')} title="Run (Space)">▶ Start</button>
    <button data-testid="sim-pause" disabled={st !== 'running'} onclick={() => call('/pause')} title="Pause (Space)">Pause</button>
    <button data-testid="sim-stop" disabled={st === 'none'} onclick={() => call('/stop')} title="Stop the simulation">Stop</button>
  </div>
  <div class="row">
    <Param label="Steps" unit="steps" tip="Steps to run with Step" min={1} step={1} slider={false} bind:value={steps} testid="sim-steps" />
    <button data-testid="sim-step" disabled={st === 'none' || st === 'running' || st === 'finished'} onclick={() => call('/step', { steps })} title="Run this many steps, then pause">Step</button>
  </div>

  <h3>Speed</h3>
  <label class="toggle" title="Run as fast as the machine goes"><input type="checkbox" bind:checked={fastest} data-testid="sim-fastest" onchange={speed} /> as fast as it goes</label>
  <Param label="Rate" unit="steps/s" tip="Simulation steps per second of wall time" min={1} max={1000} step={1} bind:value={rate} disabled={fastest} oninput={speed} testid="sim-rate" />
  <Param label="Frame every" unit="steps" tip="Send a frame to the view every k steps" min={1} max={100} step={1} bind:value={frameEvery} oninput={speed} testid="sim-frame-every" />

  <h3>Colour</h3>
  <div class="modes">
    {#each [['type', 'Type'], ['stress', 'Stress'], ['field', 'Morphogen']] as [m, label] (m)}
      <button class:active={sim.colourMode === m} data-testid={`sim-colour-${m}`} onclick={() => app.setColourMode(m as ColourMode)}
        title={{ type: 'Colour by cell type', stress: 'White (no stress) to red (the frame’s highest), as Fig. 3', field: 'The morphogen field value at each cell (viridis)' }[m]}>{label}</button>
    {/each}
  </div>
  <Param label="Particle size" unit="µm" tip="Drawn diameter of a particle" min={0.5} max={20} step={0.5} value={Number((app.scene?.frameSizeUm ?? 3).toFixed(1))}
    oninput={(v) => { if (app.scene) { app.scene.frameSizeUm = v; if (sim.lastFrame) app.scene.setFrame(sim.lastFrame, sim.colourMode); } }} testid="sim-particle-size" />

  <div class="readout" data-testid="sim-status" data-status={st} data-frames={sim.frameCount} data-render-ms={sim.renderMs.toFixed(1)} data-quantised={sim.lastQuantised}>
    <b>{st}</b> · step {sim.status.step} · {sim.status.time_s.toFixed(2)} s · {sim.status.cells} cells · {sim.status.particles} particles · {sim.status.steps_per_s.toFixed(0)} steps/s · frames {sim.frameCount}{sim.lastQuantised ? ' (u16)' : ''} ({sim.renderMs.toFixed(0)} ms each)
  </div>
  <Plot title="Cells" xLabel="time (s)" series={[{ label: 'cells', colour: '#7fd17f' }]} data={[cols[0], cols[1]]} testid="sim-plot-cells" />
  <Plot title="Stress" xLabel="time (s)" series={[{ label: 'mean stress', colour: '#f0a040' }, { label: 'max stress', colour: '#e04040' }]} data={[cols[0], cols[2], cols[3]]} testid="sim-plot-stress" />
</div>
