<script lang="ts">
  // The page: the main menu on top (as the paper's), the active menu's panel on the left, the 3D
  // view filling the rest, the time-series strip at the bottom. The grid has a column to spare
  // for the node editor of a later issue.
  import { onMount, untrack } from 'svelte';
  import { Api, type Fetch } from './lib/api';
  import { App, kMenus } from './lib/app.svelte';
  import { actionFor } from './lib/shortcuts';
  import CellsPanel from './components/CellsPanel.svelte';
  import Help from './components/Help.svelte';
  import ImportPanel from './components/ImportPanel.svelte';
  import JobBar from './components/JobBar.svelte';
  import LandmarksPanel from './components/LandmarksPanel.svelte';
  import OptimisePanel from './components/OptimisePanel.svelte';
  import SavePanel from './components/SavePanel.svelte';
  import SimulatePanel from './components/SimulatePanel.svelte';
  import TimeStrip from './components/TimeStrip.svelte';
  import Toasts from './components/Toasts.svelte';
  import View3D from './components/View3D.svelte';

  // fetch: main.ts's, which answers the requests sent ahead (lib/ahead.ts); read once.
  const props: { fetch?: Fetch } = $props();
  const app = new App(new Api(untrack(() => props.fetch)));
  // A handle for the end-to-end suite and the console (read-only use; the UI does not need it).
  (window as unknown as { boodle: App }).boodle = app;
  const running = $derived(app.jobs.filter((j) => j.state === 'running'));

  onMount(() => {
    void app.start();
    const hide = () => void app.saver.flush();
    window.addEventListener('pagehide', hide);
    return () => {
      window.removeEventListener('pagehide', hide);
      app.stream.close();
    };
  });

  function stepState(delta: number) {
    const states = app.states();
    const i = states.findIndex((s) => app.state && s.ref.series === app.state.series && s.ref.index === app.state.index);
    const next = states[i + delta];
    if (next) void app.openState(next.ref);
  }

  function keydown(e: KeyboardEvent) {
    const t = e.target as HTMLElement | null;
    const inField = !!t && (t.tagName === 'INPUT' || t.tagName === 'TEXTAREA' || t.tagName === 'SELECT' || t.isContentEditable);
    const action = actionFor(e, inField && !(t instanceof HTMLInputElement && (t.type === 'range' || t.type === 'checkbox')));
    if (!action) return;
    e.preventDefault();
    const st = app.sim.status.status;
    switch (action) {
      case 'menu-import': case 'menu-landmarks': case 'menu-cells': case 'menu-simulate': case 'menu-save': case 'menu-optimise':
        return app.setMenu(action.slice(5) as (typeof kMenus)[number]['id']);
      case 'help': app.helpOpen = !app.helpOpen; return;
      case 'escape':
        if (app.helpOpen) app.helpOpen = false;
        else app.setTool({ kind: 'none' });
        return;
      case 'undo': return void app.undo();
      case 'redo': return void app.redo();
      case 'save': return void app.save();
      case 'tool-landmark': app.setMenu('landmarks'); return app.setTool({ kind: 'add-landmark' });
      case 'tool-polygon': app.setMenu('landmarks'); return app.setTool({ kind: 'polygon' });
      case 'tool-cell':
        app.setMenu('cells');
        if (app.placeType || app.cellTypes.length) app.setTool({ kind: 'place-cell', type: app.placeType || app.cellTypes[0].name });
        return;
      case 'fit': return app.scene?.fit();
      case 'toggle-mesh': return app.toggleLayer('mesh');
      case 'toggle-cloud': return app.toggleLayer('cloud');
      case 'sim-toggle':
        if (st === 'running') void app.attempt(() => app.api.post('/api/v1/simulation/pause'));
        else if (st === 'ready' || st === 'paused') void app.attempt(() => app.api.post('/api/v1/simulation/start'));
        return;
      case 'state-prev': return stepState(-1);
      case 'state-next': return stepState(1);
    }
  }
</script>

<svelte:window onkeydown={keydown} />

<div class="layout">
  <header class="menu" data-testid="main-menu">
    <span class="brand" title="Boodle: biologist-in-the-loop developmental biology">Boodle</span>
    {#each kMenus as m (m.id)}
      <button class="menu-item" class:active={app.menu === m.id} data-testid={`menu-${m.id}`} title={`${m.label} (${m.key})`} onclick={() => app.setMenu(m.id)}>{m.label}</button>
    {/each}
    <span class="spacer"></span>
    <span class="jobs" data-testid="jobs">
      {#each running as j (j.id)}<JobBar job={j} oncancel={(id) => app.cancelJob(id)} />{/each}
    </span>
    <button class="menu-item" data-testid="help-open" title="Keyboard shortcuts (?)" onclick={() => (app.helpOpen = true)}>?</button>
  </header>

  <aside class="left" data-testid="left-panel">
    {#if app.menu === 'import'}<ImportPanel {app} />
    {:else if app.menu === 'landmarks'}<LandmarksPanel {app} />
    {:else if app.menu === 'cells'}<CellsPanel {app} />
    {:else if app.menu === 'simulate'}<SimulatePanel {app} />
    {:else if app.menu === 'save'}<SavePanel {app} />
    {:else}<OptimisePanel {app} />{/if}
  </aside>

  <main class="centre"><View3D {app} /></main>

  <div class="bottom"><TimeStrip {app} /></div>
</div>

<Toasts {app} />
{#if app.helpOpen}<Help onclose={() => (app.helpOpen = false)} />{/if}
