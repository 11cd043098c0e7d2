<script lang="ts">
  import type { App } from '../lib/app.svelte';
  let { app }: { app: App } = $props();
</script>

<div class="toasts" aria-live="polite">
  {#each app.toasts as t (t.id)}
    <div class="toast {t.kind}" role={t.kind === 'error' ? 'alert' : 'status'} data-testid={`toast-${t.kind}`}>
      <div class="toast-text">{t.text}</div>
      {#if t.detail}<div class="toast-detail">{t.detail}</div>{/if}
      <button class="small" data-testid="toast-dismiss" onclick={() => app.dismiss(t.id)} title="Dismiss">✕</button>
    </div>
  {/each}
</div>
