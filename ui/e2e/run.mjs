#!/usr/bin/env node
// The web UI end to end, against the real server (issue 9's Tests section): builds the demo
// project with `boodle demo-project`, starts `boodle serve --port 0` on it, opens the printed
// address in Debian's headless Chromium (playwright-core, swiftshader WebGL) and walks the
// paper's workflow: import → landmark → selection → cells → simulate → save → reload → optimise.
// Each step takes a screenshot into --out and checks the 3D view is not blank (pixel variance of
// the screenshot, decoded in the page). Every wait is bounded; the server is stopped at the end,
// also on a failure, and a failure exits 1 naming its step.
//
//   node ui/e2e/run.mjs --boodle build/release/apps/boodle/boodle --out /tmp/e2e-shots
// Exit code 77: something it needs is missing (ctest counts that as skipped).

import { spawn, execFile } from 'node:child_process';
import { mkdtempSync, mkdirSync, existsSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';
import { promisify } from 'node:util';
import assert from 'node:assert/strict';

const kSkip = 77;
const kChromium = process.env.BOODLE_CHROMIUM ?? '/usr/bin/chromium';
// Generous bounds: CI runs this against the ASan build (several times slower) beside other tests.
const kStepMs = 180_000;
const kGaMs = 600_000;
const here = dirname(fileURLToPath(import.meta.url));
const repo = resolve(here, '../..');

function arg(name, fallback) {
  const i = process.argv.indexOf(`--${name}`);
  return i > 0 && i + 1 < process.argv.length ? process.argv[i + 1] : fallback;
}

const boodleArg = arg('boodle', process.env.BOODLE);
const boodle = boodleArg ? resolve(boodleArg) : '';
const out = resolve(arg('out', join(tmpdir(), 'boodle-e2e-shots')));
const keep = process.argv.includes('--keep');

function skip(why) {
  console.log(`ui_e2e skipped: ${why}`);
  process.exit(kSkip);
}

if (!boodle || !existsSync(boodle)) skip(`no boodle executable (--boodle ${boodleArg ?? ''})`);
if (!existsSync(kChromium)) skip(`no ${kChromium}`);
if (!existsSync(join(repo, 'ui/dist/index.html'))) skip('no ui/dist (cd ui && npm run build)');
let chromium;
try {
  ({ chromium } = await import('playwright-core'));
} catch {
  skip('no playwright-core in ui/node_modules (cd ui && npm ci)');
}

/** Starts `boodle serve` and resolves with its URL once it prints the address line. */
function serve(project, work) {
  const child = spawn(boodle, ['serve', '--project', project, '--port', '0', '--ui', join(repo, 'ui/dist')], {
    cwd: work, stdio: ['ignore', 'pipe', 'pipe'],
  });
  let stderr = '';
  child.stderr.on('data', (d) => (stderr += d));
  const url = new Promise((ok, fail) => {
    let text = '';
    const timer = setTimeout(() => fail(new Error(`boodle serve printed no address in 30 s: ${stderr}`)), 30_000);
    child.stdout.on('data', (d) => {
      text += d;
      const m = /boodle serve: (http:\/\/\S+)/.exec(text);
      if (m) {
        clearTimeout(timer);
        ok(m[1]);
      }
    });
    child.on('error', (e) => fail(e));
    child.on('exit', (code) => fail(new Error(`boodle serve exited (${code}): ${stderr}`)));
  });
  return { child, url, stderr: () => stderr };
}

/** The 3D view's pixel variance in a screenshot, decoded in the page (Image → canvas). */
async function viewVariance(page, png) {
  const box = await page.getByTestId('view').boundingBox();
  assert.ok(box, 'the 3D view is on the page');
  const url = `data:image/png;base64,${png.toString('base64')}`;
  return page.evaluate(async ({ url, box }) => {
    const img = new Image();
    img.src = url;
    await img.decode();
    const c = document.createElement('canvas');
    c.width = Math.max(1, Math.floor(box.width));
    c.height = Math.max(1, Math.floor(box.height));
    const g = c.getContext('2d');
    g.drawImage(img, box.x, box.y, box.width, box.height, 0, 0, c.width, c.height);
    const d = g.getImageData(0, 0, c.width, c.height).data;
    let sum = 0;
    let sum2 = 0;
    const n = d.length / 4;
    for (let i = 0; i < d.length; i += 4) {
      const y = 0.299 * d[i] + 0.587 * d[i + 1] + 0.114 * d[i + 2];
      sum += y;
      sum2 += y * y;
    }
    const mean = sum / n;
    return sum2 / n - mean * mean;
  }, { url, box });
}

let shot = 0;
/** A screenshot of the step into `out`, and the check that the 3D view shows something. */
async function snapshot(page, name) {
  await page.waitForTimeout(300);  // let the render loop draw the last change
  const png = await page.screenshot();
  const file = join(out, `${String(++shot).padStart(2, '0')}-${name}.png`);
  writeFileSync(file, png);
  const v = await viewVariance(page, png);
  assert.ok(v > 4, `the 3D view is blank (pixel variance ${v.toFixed(2)}); see ${file}`);
  return v;
}

const attr = (page, id, name) => page.getByTestId(id).getAttribute(name);

/** Waits (bounded) until `fn()` is truthy in the test, polling every 200 ms. */
async function until(what, fn, ms = kStepMs) {
  const end = Date.now() + ms;
  for (;;) {
    const v = await fn().catch(() => undefined);
    if (v) return v;
    if (Date.now() > end) throw new Error(`timed out after ${ms / 1000} s waiting for ${what}`);
    await new Promise((r) => setTimeout(r, 200));
  }
}

async function fill(page, id, value) {
  const input = page.getByTestId(id);
  await input.fill(String(value));
  await input.dispatchEvent('change');
}

const steps = [];
const errors = [];
const step = (name, fn) => steps.push({ name, fn });

let demo = '';
step('import', async (page) => {
  await page.getByTestId('menu-import').click();
  await page.getByTestId('import-path').fill(join(demo, 'phantom/stage1.nrrd'));
  await page.getByTestId('import-series').fill('e2e');
  await page.getByTestId('import-run').click();
  await until('the import job to be done', async () => (await attr(page, 'import-stages', 'data-state')) === 'done');
  await page.getByTestId('import-result').waitFor({ timeout: kStepMs });
});

step('landmark', async (page) => {
  await page.getByTestId('menu-landmarks').click();
  await page.getByTestId('subtab-landmarks').click();
  await until('the new state\'s view to load', async () => !(await page.getByTestId('view-loading').isVisible()));
  await page.getByTestId('view-fit').click();
  await page.getByTestId('landmark-add-tool').click();
  const box = await page.getByTestId('view').boundingBox();
  // The tissue fills the fitted view's middle: try the centre, then points around it.
  const items = page.getByTestId('landmark-list').locator('li');
  const before = await items.count();
  for (const [fx, fy] of [[0.5, 0.5], [0.45, 0.5], [0.55, 0.5], [0.5, 0.45], [0.5, 0.55], [0.4, 0.4]]) {
    await page.mouse.click(box.x + fx * box.width, box.y + fy * box.height);
    const added = await until('a landmark', async () => (await items.count()) > before, 10_000).catch(() => false);
    if (added) break;
  }
  assert.ok((await items.count()) > before, 'a click on the view added a landmark');
  await page.getByTestId('landmark-add-tool').click();  // the tool off again
});

step('selection', async (page) => {
  await page.getByTestId('subtab-selections').click();
  await page.getByTestId('selection-mode-sphere').click();
  await fill(page, 'selection-radius', 80);
  await until('a non-empty preview', async () => Number((await page.getByTestId('selection-count').textContent()).replace(/\D/g, '')) > 0);
  await page.getByTestId('selection-name').fill('e2e-sphere');
  await page.getByTestId('selection-save').click();
  await page.getByTestId('selection-show-e2e-sphere').waitFor({ timeout: kStepMs });
});

step('cells', async (page) => {
  await page.getByTestId('menu-cells').click();
  await page.getByTestId('populate-selection').selectOption('e2e-sphere');
  await page.getByTestId('populate-run').click();
  await until('placed cells', async () => (await page.getByTestId('cell-counts').locator('li').count()) > 0);
});

step('simulate', async (page) => {
  await page.getByTestId('menu-simulate').click();
  await page.getByTestId('sim-create').click();
  await until('a ready simulation', async () => (await attr(page, 'sim-status', 'data-status')) === 'ready');
  const frames0 = Number(await attr(page, 'sim-status', 'data-frames'));
  await fill(page, 'sim-steps', 100);
  await page.getByTestId('sim-step').click();
  await until('frames while it steps', async () => Number(await attr(page, 'sim-status', 'data-frames')) > frames0 + 1);
  await until('the 100 steps to end (paused)', async () => (await attr(page, 'sim-status', 'data-status')) === 'paused');
});

step('save', async (page, ctx) => {
  await page.getByTestId('menu-save').click();
  await page.getByTestId('save-run').click();
  ctx.session = await until('the stored session', async () => {
    const s = await page.evaluate(() => fetch('/api/v1/session').then((r) => r.json()));
    return s && s.menu === 'save' ? s : null;
  });
});

step('reload', async (page, ctx) => {
  await page.reload();
  await page.getByTestId('main-menu').waitFor({ timeout: kStepMs });
  await until('the saved menu', async () => (await page.getByTestId('menu-save').getAttribute('class')).includes('active'));
  const s = await page.evaluate(() => fetch('/api/v1/session').then((r) => r.json()));
  assert.deepEqual(s.state, ctx.session.state, 'the reloaded session opens the same state');
  await until('the view to load', async () => !(await page.getByTestId('view-loading').isVisible()));
});

step('optimise', async (page) => {
  await page.getByTestId('menu-optimise').click();
  await page.getByTestId('opt-experiment').fill(join(repo, 'scenes/mock-experiment.json'));
  await page.getByTestId('opt-name').fill('e2e-ga');
  await fill(page, 'opt-generations', 2);
  await fill(page, 'opt-population', 4);
  await fill(page, 'opt-particles', 1);
  await page.getByTestId('opt-run').click();
  await until('two generations on the fitness plot', async () => Number(await attr(page, 'opt-plot-fitness', 'data-points')) >= 2, kGaMs);
  await until('the run to end', async () => !(await page.getByTestId('opt-run').isDisabled()), kGaMs);
});

async function main() {
  mkdirSync(out, { recursive: true });
  const work = mkdtempSync(join(tmpdir(), 'boodle-e2e-'));
  demo = join(work, 'demo');
  let server = null;
  let browser = null;
  let current = 'demo-project';
  const t0 = Date.now();
  try {
    await promisify(execFile)(boodle, ['demo-project', '--out', demo], { timeout: 300_000 });
    current = 'serve';
    server = serve(join(demo, 'project'), work);
    const url = await server.url;
    current = 'open';
    browser = await chromium.launch({
      executablePath: kChromium, headless: true, timeout: kStepMs,
      args: ['--no-sandbox', '--enable-unsafe-swiftshader', '--use-angle=swiftshader', '--disable-dev-shm-usage'],
    });
    const page = await browser.newPage({ viewport: { width: 1280, height: 800 } });
    page.setDefaultTimeout(kStepMs);
    page.on('pageerror', (e) => errors.push(String(e?.stack ?? e)));
    // A 4xx is an answer the UI handles (an unknown landmark set of a new state is a 404); a
    // 5xx is a server failure.
    page.on('response', (r) => r.status() >= 500 && errors.push(`HTTP ${r.status()} ${r.request().method()} ${r.url()}`));
    await page.goto(url, { timeout: kStepMs });
    await page.getByTestId('main-menu').waitFor();
    await until('the stream to connect', async () => (await page.getByTestId('stream-status').textContent()) === 'live');
    await until('the view to load', async () => !(await page.getByTestId('view-loading').isVisible()));
    const ctx = {};
    for (const s of steps) {
      current = s.name;
      const t = Date.now();
      await s.fn(page, ctx);
      const v = await snapshot(page, s.name);
      console.log(`ok ${s.name} (${((Date.now() - t) / 1000).toFixed(1)} s, view variance ${v.toFixed(0)})`);
    }
    assert.deepEqual(errors, [], 'no uncaught errors in the page and no 5xx answers');
    console.log(`ui_e2e passed in ${((Date.now() - t0) / 1000).toFixed(1)} s; screenshots in ${out}`);
    return 0;
  } catch (e) {
    console.error(`ui_e2e FAILED at step "${current}": ${e?.stack ?? e}`);
    if (errors.length) console.error(`page errors:\n${errors.join('\n')}`);
    if (server) console.error(`server stderr:\n${server.stderr().slice(-2000)}`);
    return 1;
  } finally {
    await browser?.close().catch(() => {});
    if (server && server.child.exitCode === null) {
      server.child.kill('SIGTERM');
      await new Promise((r) => { server.child.once('exit', r); setTimeout(r, 5_000); });
      if (server.child.exitCode === null) server.child.kill('SIGKILL');
    }
    if (!keep) rmSync(work, { recursive: true, force: true });
  }
}

process.exit(await main());
