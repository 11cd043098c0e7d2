<script lang="ts">
  // Save: every edit is already stored by the server; this writes the UI's session (state, menu,
  // camera, ...) and reports what is stored. The session is also saved by itself, a moment after
  // each change, so a reload always comes back here.
  import type { App } from '../lib/app.svelte';
  let { app }: { app: App } = $props();
  let saving = $state(false);
  async function save() {
    saving = true;
    await app.save();
    saving = false;
  }
  const states = $derived(app.states());
</script>

<div class="panel" data-testid="panel-save">
  <h2>Save</h2>
  <p>Imports, landmarks, selections and cells are stored as you make them. <b>Save</b> also writes the view (the open state, the menu, the camera) so that a reload of this page comes back to it.</p>
  <button class="primary" data-testid="save-run" disabled={saving} onclick={save} title="Save the session (Ctrl+S)">Save</button>
  <h3>Project</h3>
  <p data-testid="save-project"><code>{app.project?.project ?? '…'}</code></p>
  <p>{states.length} state(s) in {app.project?.catalogue?.series.length ?? 0} series.</p>
</div>
