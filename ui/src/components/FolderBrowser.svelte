<script lang="ts">
  // A folder browser over GET /api/v1/browse, limited to the server's allowed roots. A DICOM
  // folder or a volume file is chosen with "Use"; folders open with a click.
  import type { App } from '../lib/app.svelte';
  import type { BrowseAnswer } from '../lib/api';

  interface Props { app: App; start: string; onpick: (path: string) => void; onclose: () => void; testid: string }
  let { app, start, onpick, onclose, testid }: Props = $props();
  let listing = $state<BrowseAnswer | null>(null);

  function join(dir: string, name: string): string {
    return dir.endsWith('/') ? dir + name : `${dir}/${name}`;
  }

  async function open(path: string) {
    const r = await app.attempt(() => app.api.get<BrowseAnswer>('/api/v1/browse', path ? { path } : undefined));
    if (r) listing = r;
  }

  $effect(() => {
    void open(start);
  });
</script>

<div class="browser" data-testid={testid}>
  <div class="browser-head">
    <code class="browser-path" title="The folder shown">{listing?.path ?? '…'}</code>
    <button class="small" data-testid={`${testid}-close`} onclick={onclose} title="Close the browser">✕</button>
  </div>
  <div class="browser-actions">
    <button class="small" disabled={!listing?.parent} data-testid={`${testid}-up`} onclick={() => listing?.parent && open(listing.parent)} title="The parent folder">↑ Up</button>
    {#each listing?.roots ?? [] as root, i (root)}
      <button class="small" data-testid={`${testid}-root-${i}`} onclick={() => open(root)} title={`Allowed root ${root}`}>{root}</button>
    {/each}
    <button class="small primary" disabled={!listing} data-testid={`${testid}-use-folder`} onclick={() => listing && onpick(listing.path)} title="Use this folder (a DICOM series)">Use this folder</button>
  </div>
  <ul class="browser-list">
    {#each listing?.entries ?? [] as e, i (e.name)}
      <li>
        {#if e.kind === 'dir'}
          <button class="link" data-testid={`${testid}-entry-${i}`} onclick={() => listing && open(join(listing.path, e.name))}>▸ {e.name}/{#if e.format}<span class="badge">{e.format}</span>{/if}</button>
        {:else}
          <button class="link" data-testid={`${testid}-entry-${i}`} onclick={() => listing && onpick(join(listing.path, e.name))}>{e.name}{#if e.format}<span class="badge">{e.format}</span>{/if}</button>
        {/if}
      </li>
    {:else}
      <li class="muted">empty</li>
    {/each}
  </ul>
</div>
