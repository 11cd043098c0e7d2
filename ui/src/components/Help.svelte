<script lang="ts">
  import { kShortcuts } from '../lib/shortcuts';
  let { onclose }: { onclose: () => void } = $props();
</script>

<div class="overlay" role="presentation" onclick={onclose} data-testid="help-overlay">
  <div class="help" role="dialog" aria-label="Keyboard shortcuts" tabindex="-1" onclick={(e) => e.stopPropagation()} onkeydown={() => {}}>
    <h2>Keyboard shortcuts</h2>
    <table>
      <tbody>
        {#each kShortcuts as s (s.keys)}
          <tr><td><kbd>{s.keys}</kbd></td><td>{s.what}</td></tr>
        {/each}
      </tbody>
    </table>
    <p class="muted">Mouse: left-drag orbits, right-drag pans, the wheel zooms. A click (no drag) picks the voxel under the pointer; with a tool active it adds a landmark, a polygon pin or a cell there.</p>
    <button data-testid="help-close" onclick={onclose}>Close</button>
  </div>
</div>
