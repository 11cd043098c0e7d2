<script lang="ts">
  // A gallery card's picture of a genome's phenotype: its hull at the last target time (purple)
  // against the target's hull (red), projected onto their two widest axes. Loaded (one
  // re-evaluation on the server, queued) only while the GA is not running, so the thumbnails do
  // not slow the run: pause it to look and rate.
  import type { OptimiseModel } from '../lib/optimise.svelte';
  import { hullThumbnail, type HullThumbnail } from '../lib/thumbnail';

  let { opt, generation, genome, running, testid }: { opt: OptimiseModel; generation: number; genome: number; running: boolean; testid: string } = $props();
  let thumb = $state<HullThumbnail | null>(null);
  let phase = $state<'waiting' | 'loading' | 'ready' | 'failed'>('waiting');
  let time = $state<number | null>(null);

  $effect(() => {
    const key = `${opt.run}/${generation}/${genome}`;
    if (running) return;
    let alive = true;
    phase = 'loading';
    opt.phenotype(generation, genome).then(
      (targets) => {
        if (!alive || key !== `${opt.run}/${generation}/${genome}`) return;
        const last = targets[targets.length - 1];
        thumb = last ? hullThumbnail(last.hull, last.target_hull) : null;
        time = last?.time_s ?? null;
        phase = thumb && (thumb.phenotype || thumb.target) ? 'ready' : 'failed';
      },
      () => alive && (phase = 'failed'),
    );
    return () => (alive = false);
  });
</script>

<div class="thumb-genome" data-testid={testid} data-state={phase}
  title={time !== null ? `The phenotype's hull at t = ${time} s (purple) against the target's hull (red), seen along its thinnest axis` : 'The phenotype against the target (loads while the GA is paused or done)'}>
  {#if thumb}
    <svg viewBox={thumb.viewBox} preserveAspectRatio="xMidYMid meet" role="img" aria-label="phenotype hull against the target hull">
      <path d={thumb.target} fill="#e0402a" fill-opacity="0.35" />
      <path d={thumb.phenotype} fill="#9b6bd8" fill-opacity="0.6" />
    </svg>
  {:else}
    <span class="muted">{phase === 'loading' ? 'rendering…' : phase === 'failed' ? 'no picture' : 'pause to see'}</span>
  {/if}
</div>
