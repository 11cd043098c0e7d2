#!/usr/bin/env node
// The browser half of bench/serve_perf.sh: serves a project with the real `boodle serve` and
// opens the UI in Debian's headless Chromium with SwiftShader (CPU rendering, as ui/e2e/run.mjs
// launches it), then measures
//   - the time from opening the page to performance.mark('boodle:cloud-shown') (the first
//     voxel cloud picture on screen), cold (the server loads the scan) and warm (a reload: the
//     session's scan cache holds it);
//   - the render time of simulation frames (the 3D view's data-render-ms: the particle buffers'
//     update + renderer.render, drawing finished) while a live simulation of --scene streams,
//     median and p90 over --frames frames after a few warm-up frames.
// Prints TSV rows: metric, value, unit. Exits 77 when something it needs is missing.
//
//   node bench/ui_perf.mjs --boodle build/release/apps/boodle/boodle --project P --scene S.json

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

function skip(why) {
  console.error(`ui_perf skipped: ${why}`);
  process.exit(77);
}
if (!existsSync(boodle)) skip(`no ${boodle}`);
if (!existsSync(kChromium)) skip(`no ${kChromium}`);
if (!existsSync(join(repo, 'ui/dist/index.html'))) skip('no ui/dist (cd ui && npm run build)');
let chromium;
try {
  ({ chromium } = createRequire(join(repo, 'ui/package.json'))('playwright-core'));
} catch {
  skip('no playwright-core in ui/node_modules');
}

/** `boodle serve` on the project; resolves with the printed URL. */
function serve() {
  const child = spawn(boodle, ['serve', '--project', project, '--port', '0', '--ui', join(repo, 'ui/dist')], {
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

const server = serve();
let browser;
try {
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
  browser = await chromium.launch({
    executablePath: kChromium, headless: true,
    args: ['--no-sandbox', '--enable-unsafe-swiftshader', '--use-angle=swiftshader', '--disable-dev-shm-usage'],
  });
  const page = await browser.newPage({ viewport: { width: 1280, height: 800 } });
  page.setDefaultTimeout(timeoutMs);
  // Cold: the first view of the state, the server loads its scan; warm: a reload, the session's
  // scan cache holds it.
  const cold = await cloudShown(page, url);
  const warm = await cloudShown(page, url);
  const summary = await api('GET', `/api/v1/states/${series}/${index}`);
  console.log(`cloud_voxels\t${summary.voxels}\tvoxels`);
  console.log(`cloud_shown_cold_ms\t${cold.toFixed(0)}\tms`);
  console.log(`cloud_shown_warm_ms\t${warm.toFixed(0)}\tms`);
  if (scene) {
    const { particles, times } = await frameTimes(page, api);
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
  server.child.kill('SIGINT');
}
