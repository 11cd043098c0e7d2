<script lang="ts">
  // The time series (the paper's Fig. 5): one thumbnail per state, a maximum-intensity projection
  // from GET STATE/thumbnail drawn from its BIMG bytes. A click opens that state.
  import type { App } from '../lib/app.svelte';
  import { sameState, statePath, type StateRef } from '../lib/api';
  import { decodeImage } from '../lib/binary';

  let { app }: { app: App } = $props();
  const states = $derived(app.states());

  function thumbnail(canvas: HTMLCanvasElement, ref: StateRef) {
    let alive = true;
    app.api.binary(statePath(ref, '/thumbnail') + '?size=96').then((bytes) => {
      if (!alive) return;
      const img = decodeImage(bytes);
      canvas.width = img.width;
      canvas.height = img.height;
      const ctx = canvas.getContext('2d');
      if (!ctx) return;
      const data = ctx.createImageData(img.width, img.height);
      for (let i = 0; i < img.pixels.length; ++i) {
        const v = img.pixels[i];
        data.data.set([v, v, v, 255], 4 * i);
      }
      ctx.putImageData(data, 0, 0);
    }, () => canvas.classList.add('missing'));
    return { destroy: () => (alive = false) };
  }
</script>

<footer class="strip" data-testid="time-strip">
  {#each states as s, i (`${s.ref.series}/${s.ref.index}`)}
    <button class="thumb" class:active={sameState(s.ref, app.state)} data-testid={`state-thumb-${i}`}
      title={`${s.ref.series} #${s.ref.index}${s.time_h !== null ? `, ${s.time_h} h` : ''}${s.label ? ` — ${s.label}` : ''}`}
      onclick={() => app.openState(s.ref)}>
      <canvas use:thumbnail={s.ref} width="96" height="96"></canvas>
      <span class="thumb-label">{s.ref.series} #{s.ref.index}{s.time_h !== null ? ` · ${s.time_h} h` : ''}</span>
    </button>
  {:else}
    <div class="muted strip-empty">No states yet: import a scan (Import, 1).</div>
  {/each}
</footer>
