#!/usr/bin/env node
// The browser half of bench/serve_perf.sh: serves a project with the real `boodle serve` and
// opens the UI in Debian's headless Chromium with SwiftShader (CPU rendering, as ui/e2e/run.mjs
// launches it), then measures
//   - the time from opening the page to performance.mark('boodle:cloud-shown') (the first
//     voxel cloud picture on screen): cold (a server just started, which loads the scan) and
//     warm (a reload: the session's scan cache holds it), --repeats times, each cold load on a
//     new server. The first cold load is also the browser's first page (Chromium just launched:
//     its GPU process and renderer start); the others open a new tab of the running browser, as
//     a user's browser is. Medians over the repeats, and the first apart;
//   - the render time of simulation frames (the 3D view's data-render-ms: the particle buffers'
//     update + renderer.render, drawing finished) while a live simulation of --scene streams,
//     median and p90 over --frames frames after a few warm-up frames.
// Prints TSV rows: metric, value, unit. Exits 77 when something it needs is missing.
//
//   node bench/ui_perf.mjs --boodle build/release/apps/boodle/boodle --project P [--scene S.json]
//       [--repeats 5] [--ui DIR]
// Without --scene only the cloud is measured; with it only the frames.

import { spawn } from 'node:child_process';
import { existsSync } from 'node:fs';
import { createRequire } from 'node:module';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';

const here = dirname(fileURLToPath(import.meta.url));
const repo = resolve(here, '..');
const kChromium = process.env.BOODLE_CHROMIUM ?? '/usr/bin/chromium';
const kWarmupFrames = 3;

function arg(name, fallback) {
  const i = process.argv.indexOf(`--${name}`);
  return i > 0 && i + 1 < process.argv.length ? process.argv[i + 1] : fallback;
}
const boodle = resolve(arg('boodle', 'build/release/apps/boodle/boodle'));
const project = resolve(arg('project', ''));
const scene = arg('scene', '');
const series = arg('series', 'phantom');
const index = Number(arg('index', '0'));
const frames = Number(arg('frames', '50'));
const simThreads = Number(arg('sim-threads', '1'));
const stepsPerS = Number(arg('steps-per-s', '5'));
const timeoutMs = Number(arg('timeout-s', '300')) * 1000;
const repeats = Math.max(2, Number(arg('repeats', '5')));
const uiDir = resolve(arg('ui', join(repo, 'ui/dist')));  // another UI build, to compare

function skip(why) {
  console.error(`ui_perf skipped: ${why}`);
  process.exit(77);
}
if (!existsSync(boodle)) skip(`no ${boodle}`);
if (!existsSync(kChromium)) skip(`no ${kChromium}`);
if (!existsSync(join(uiDir, 'index.html'))) skip(`no ${uiDir}/index.html (cd ui && npm run build)`);
let chromium;
try {
  ({ chromium } = createRequire(join(repo, 'ui/package.json'))('playwright-core'));
} catch {
  skip('no playwright-core in ui/node_modules');
}

/** `boodle serve` on the project; resolves with the printed URL. */
function serve() {
  const child = spawn(boodle, ['serve', '--project', project, '--port', '0', '--ui', uiDir], {
    stdio: ['ignore', 'pipe', 'inherit'],
  });
  const url = new Promise((ok, fail) => {
    let text = '';
    const timer = setTimeout(() => fail(new Error('boodle serve printed no address in 60 s')), 60_000);
    child.stdout.on('data', (d) => {
      const m = /boodle serve: (http:\/\/\S+)/.exec((text += d));
      if (m) {
        clearTimeout(timer);
        ok(m[1]);
      }
    });
    child.on('exit', (code) => fail(new Error(`boodle serve exited (${code})`)));
  });
  return { child, url };
}

async function until(what, fn) {
  const end = Date.now() + timeoutMs;
  for (;;) {
    const v = await fn().catch(() => undefined);
    if (v !== undefined && v !== null && v !== false) return v;
    if (Date.now() > end) throw new Error(`timed out waiting for ${what}`);
    await new Promise((r) => setTimeout(r, 50));
  }
}

const quantile = (sorted, q) => sorted[Math.min(sorted.length - 1, Math.floor(q * (sorted.length - 1) + 0.5))];

/** Milliseconds from navigation start to the cloud-shown mark of a fresh load of `url`. */
async function cloudShown(page, url) {
  await page.goto(url);
  return until('boodle:cloud-shown', () =>
    page.evaluate(() => performance.getEntriesByName('boodle:cloud-shown')[0]?.startTime ?? null));
}

/** Render times of `frames` simulation frames (after the warm-up), from data-render-ms. */
async function frameTimes(page, api) {
  await page.evaluate(() => {
    const host = document.querySelector('[data-testid="view"] .view-canvas');
    window.__renderMs = [];
    new MutationObserver(() => window.__renderMs.push(Number(host.dataset.renderMs))).observe(host, {
      attributes: true, attributeFilter: ['data-frames'],
    });
  });
  const created = await api('POST', '/api/v1/simulation', {
    state: { series, index }, scene: resolve(scene), threads: simThreads,
    speed: { steps_per_s: stepsPerS, frame_every: 1 },
  });
  await api('POST', '/api/v1/simulation/start');
  const times = await until(`${frames} frames`, () =>
    page.evaluate((n) => (window.__renderMs.length >= n ? window.__renderMs : null), frames + kWarmupFrames));
  await api('POST', '/api/v1/simulation/stop');
  return { particles: created.particles, times: times.slice(kWarmupFrames) };
}

const median = (xs) => quantile([...xs].sort((a, b) => a - b), 0.5);

/** A running server with its API client; the page opens the state (series, index). */
async function started() {
  const server = serve();
  // perf=1: the 3D view times each frame's drawing to its end (data-render-ms; docs/ui.md).
  const url = `${await server.url}&perf=1`;
  const base = new URL(url);
  const token = base.searchParams.get('token');
  const api = async (method, path, body) => {
    const r = await fetch(new URL(path, base), {
      method, headers: { Authorization: `Bearer ${token}`, 'Content-Type': 'application/json' },
      body: body === undefined ? undefined : JSON.stringify(body),
    });
    if (!r.ok) throw new Error(`${method} ${path}: ${r.status} ${await r.text()}`);
    return r.json();
  };
  // The page opens the session's state: make it this one.
  await api('PUT', '/api/v1/session', { state: { series, index } });
  return { server, url, api };
}

const servers = [];
let browser;
try {
  browser = await chromium.launch({
    executablePath: kChromium, headless: true,
    args: ['--no-sandbox', '--enable-unsafe-swiftshader', '--use-angle=swiftshader', '--disable-dev-shm-usage'],
  });
  const newPage = async () => {
    const page = await browser.newPage({ viewport: { width: 1280, height: 800 } });
    page.setDefaultTimeout(timeoutMs);
    return page;
  };
  if (!scene) {
    const cold = [], warm = [];
    let voxels = 0;
    for (let r = 0; r < repeats; ++r) {
      const s = await started();
      servers.push(s.server);
      const page = await newPage();
      cold.push(await cloudShown(page, s.url));
      warm.push(await cloudShown(page, s.url));
      voxels = (await s.api('GET', `/api/v1/states/${series}/${index}`)).voxels;
      await page.close();
      s.server.child.kill('SIGINT');
    }
    console.log(`cloud_voxels\t${voxels}\tvoxels`);
    console.log(`cloud_repeats\t${repeats}\truns`);
    console.log(`cloud_shown_first_ms\t${cold[0].toFixed(0)}\tms`);
    console.log(`cloud_shown_cold_ms\t${median(cold.slice(1)).toFixed(0)}\tms`);
    console.log(`cloud_shown_cold_max_ms\t${Math.max(...cold.slice(1)).toFixed(0)}\tms`);
    console.log(`cloud_shown_warm_ms\t${median(warm).toFixed(0)}\tms`);
    console.error(`ui_perf: cold ${cold.map((x) => x.toFixed(0)).join(' ')}; warm ${warm.map((x) => x.toFixed(0)).join(' ')}`);
  } else {
    const s = await started();
    servers.push(s.server);
    const page = await newPage();
    await cloudShown(page, s.url);
    const { particles, times } = await frameTimes(page, s.api);
    const sorted = [...times].sort((a, b) => a - b);
    console.log(`render_particles\t${particles}\tparticles`);
    console.log(`render_frames\t${times.length}\tframes`);
    console.log(`render_median_ms\t${quantile(sorted, 0.5).toFixed(1)}\tms`);
    console.log(`render_p90_ms\t${quantile(sorted, 0.9).toFixed(1)}\tms`);
  }
} catch (e) {
  console.error(`ui_perf: ${e?.stack ?? e}`);
  process.exitCode = 1;
} finally {
  await browser?.close();
  for (const server of servers) server.child.kill('SIGINT');
}
