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
import { copyFileSync, mkdtempSync, mkdirSync, existsSync, rmSync, writeFileSync } from 'node:fs';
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

/** The pixel variance of element `id` (default the 3D view) in a screenshot, decoded in the
 *  page (Image → canvas). */
async function viewVariance(page, png, id = 'view') {
  const box = await page.getByTestId(id).boundingBox();
  assert.ok(box, `${id} is on the page`);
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

/** The JSON of a GET from the page (its cookie carries the token). */
const getJson = (page, path) => page.evaluate((p) => fetch(p).then((r) => r.json()), path);

/** Every parameter of a panel has a tooltip, and a numeric one names its unit (or "no unit"). */
async function checkTooltips(page, panel) {
  const missing = await page.getByTestId(panel).evaluate((root) => {
    const out = [];
    for (const p of root.querySelectorAll('label.param'))
      if (!/\b(unit|no unit)\b/.test(p.title)) out.push(`${p.textContent.trim()}: "${p.title}"`);
    for (const el of root.querySelectorAll('input, select'))
      if (!el.closest('[title]')) out.push(el.dataset.testid ?? el.outerHTML.slice(0, 80));
    return out;
  });
  assert.deepEqual(missing, [], `parameters of ${panel} without a tooltip (or its unit)`);
}

/** A number shown in an element (digits only: "1,234 voxels" is 1234). */
const numberIn = async (page, id) => Number((await page.getByTestId(id).textContent()).replace(/\D/g, ''));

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
  // Fig. 4's dialogue: path (with the browser), downsampling 1.2–2.2, series and index, time in
  // hours; and the segmentation settings, opened to check their tooltips.
  for (const id of ['import-path', 'import-browse', 'import-downsample', 'import-downsample-slider', 'import-series', 'import-index', 'import-time'])
    await page.getByTestId(id).waitFor({ timeout: 5_000 });
  assert.equal(await page.getByTestId('import-downsample-slider').getAttribute('min'), '1.2');
  assert.equal(await page.getByTestId('import-downsample-slider').getAttribute('max'), '2.2');
  await page.getByTestId('import-segmentation').locator('summary').click();
  await checkTooltips(page, 'panel-import');
  await page.getByTestId('import-segmentation').locator('summary').click();  // folded again: the stages show
  await page.getByTestId('import-path').fill(join(demo, 'phantom/stage1.nrrd'));
  await page.getByTestId('import-series').fill('e2e');
  await page.getByTestId('import-run').click();
  await until('the import job to be done', async () => (await attr(page, 'import-stages', 'data-state')) === 'done');
  await page.getByTestId('import-result').waitFor({ timeout: kStepMs });
  await until('the new state\'s view to load', async () => !(await page.getByTestId('view-loading').isVisible()));
});

step('landmark', async (page) => {
  await page.getByTestId('menu-landmarks').click();
  await page.getByTestId('subtab-landmarks').click();
  await until('the new state\'s view to load', async () => !(await page.getByTestId('view-loading').isVisible()));
  await page.getByTestId('view-fit').click();
  await page.getByTestId('landmark-add-tool').click();
  const box = await page.getByTestId('view').boundingBox();
  // The tissue fills the fitted view's middle: try the centre, then points around it. Only the
  // landmarks' own rows count: an empty set shows one placeholder row (counting it made a first
  // landmark look like none, and the next click added a second one). Each click waits for its
  // answer, a landmark or the "no tissue" toast, so a slow answer never gets a second click.
  const items = page.getByTestId('landmark-list').locator('li[data-testid^="landmark-"]');
  const misses = page.getByTestId('toast-error');
  const before = await items.count();
  for (const [fx, fy] of [[0.5, 0.5], [0.45, 0.5], [0.55, 0.5], [0.5, 0.45], [0.5, 0.55], [0.4, 0.4]]) {
    const missed = await misses.count();
    await page.mouse.click(box.x + fx * box.width, box.y + fy * box.height);
    await until('the click\'s answer', async () => (await items.count()) > before || (await misses.count()) > missed);
    if ((await items.count()) > before) break;
  }
  assert.equal(await items.count(), before + 1, 'one click on the view added one landmark');
  await page.getByTestId('landmark-add-tool').click();  // the tool off again
  await checkTooltips(page, 'panel-landmarks');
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

// Fig. 6: pins clicked around the middle of the fitted view, closed by clicking the first pin
// again; the voxels inside along the view direction are previewed and stored.
step('polygon', async (page) => {
  await page.getByTestId('selection-mode-polygon').click();
  await page.getByTestId('view-fit').click();
  const box = await page.getByTestId('view').boundingBox();
  const at = ([fx, fy]) => [box.x + fx * box.width, box.y + fy * box.height];
  const pins = [[0.42, 0.4], [0.58, 0.4], [0.6, 0.58], [0.4, 0.6]];
  const hint = page.getByTestId('polygon-hint');
  for (let i = 0; i < pins.length; ++i) {
    await page.mouse.click(...at(pins[i]));
    await until(`pin ${i + 1}`, async () => (await hint.textContent()).includes(`(${i + 1} so far)`));
  }
  await page.mouse.click(...at(pins[0]));
  await until('the polygon to close', async () => (await hint.textContent()).includes(`Closed with ${pins.length} pins`));
  await until('a non-empty polygon preview', async () => (await numberIn(page, 'selection-count')) > 0);
  await checkTooltips(page, 'panel-selections');
  await page.getByTestId('selection-name').fill('e2e-polygon');
  await page.getByTestId('selection-save').click();
  await page.getByTestId('selection-show-e2e-polygon').waitFor({ timeout: kStepMs });
});

step('cells', async (page) => {
  await page.getByTestId('menu-cells').click();
  await page.getByTestId('populate-selection').selectOption('e2e-sphere');
  await page.getByTestId('populate-run').click();
  await until('placed cells', async () => (await page.getByTestId('cell-counts').locator('li').count()) > 0);
});

step('simulate', async (page) => {
  await page.getByTestId('menu-simulate').click();
  await checkTooltips(page, 'panel-simulate');
  // u16 frames (docs/protocol.md, the frame format): the stream's frames come quantised.
  await page.getByTestId('sim-quantise').check();
  await page.getByTestId('sim-create').click();
  await until('a ready simulation', async () => (await attr(page, 'sim-status', 'data-status')) === 'ready');
  const frames0 = Number(await attr(page, 'sim-status', 'data-frames'));
  await fill(page, 'sim-steps', 100);
  await page.getByTestId('sim-step').click();
  await until('frames while it steps', async () => Number(await attr(page, 'sim-status', 'data-frames')) > frames0 + 1);
  await until('the 100 steps to end (paused)', async () => (await attr(page, 'sim-status', 'data-status')) === 'paused');
  assert.equal(await attr(page, 'sim-status', 'data-quantised'), 'true', 'the frames came quantised (u16)');
});

const simStatus = (page) => attr(page, 'sim-status', 'data-status');
const simFrames = async (page) => Number(await attr(page, 'sim-status', 'data-frames'));
const simStep = async (page) => (await getJson(page, '/api/v1/simulation')).step;

// Start, pause, step, resume and stop, with frames and the live plots growing.
step('sim-controls', async (page) => {
  let frames = await simFrames(page);
  await page.getByTestId('sim-start').click();
  await until('running', async () => (await simStatus(page)) === 'running');
  await until('frames while running', async () => (await simFrames(page)) > frames + 1);
  await page.getByTestId('sim-pause').click();
  await until('paused', async () => (await simStatus(page)) === 'paused');
  const paused = await simStep(page);
  await fill(page, 'sim-steps', 10);
  await page.getByTestId('sim-step').click();
  await until('the 10 steps', async () => (await simStatus(page)) === 'paused' && (await simStep(page)) === paused + 10);
  frames = await simFrames(page);
  await page.getByTestId('sim-start').click();  // resume
  await until('running again', async () => (await simStatus(page)) === 'running');
  await until('frames after resuming', async () => (await simFrames(page)) > frames);
  for (const plot of ['sim-plot-cells', 'sim-plot-stress'])
    await until(`points on ${plot}`, async () => Number(await attr(page, plot, 'data-points')) >= 2);
  await page.getByTestId('sim-stop').click();
  await until('finished', async () => (await simStatus(page)) === 'finished');
  assert.ok(await page.getByTestId('sim-start').isDisabled(), 'a stopped simulation does not start again');
});

for (const [mode, name] of [['stress', 'colour-stress'], ['field', 'colour-morphogen']])
  step(name, async (page) => {
    await page.getByTestId(`sim-colour-${mode}`).click();
    await until(`colour by ${mode}`, async () => (await page.getByTestId(`sim-colour-${mode}`).getAttribute('class')).includes('active'));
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

// The shortcut list ("?"), over the page.
step('help', async (page) => {
  await page.keyboard.press('?');
  const rows = page.getByTestId('help-overlay').locator('tr');
  await rows.first().waitFor({ timeout: 5_000 });
  assert.ok((await rows.count()) >= 10, 'the help lists the shortcuts');
  for (const keys of ['Ctrl+Z', 'Esc', 'Space']) assert.ok((await page.getByTestId('help-overlay').textContent()).includes(keys), `the help lists ${keys}`);
});

const run = (page) => getJson(page, '/api/v1/runs/e2e-ga');

// Run, pause (after the generation in progress), rate a genome of the gallery, resume.
step('optimise-paused', async (page) => {
  await page.keyboard.press('Escape');
  await page.getByTestId('menu-optimise').click();
  await checkTooltips(page, 'panel-optimise');
  // The server reads an experiment only from inside its allowed roots: main() copied it there.
  await page.getByTestId('opt-experiment').fill(join(demo, 'mock-experiment.json'));
  await page.getByTestId('opt-name').fill('e2e-ga');
  await fill(page, 'opt-generations', 2);
  await fill(page, 'opt-population', 4);
  await fill(page, 'opt-particles', 1);
  await page.getByTestId('opt-run').click();
  // Pause once the first generation is being evaluated (a pause before it stores nothing).
  await until('the first generation to start', async () =>
    (await getJson(page, '/api/v1/jobs')).some((j) => j.kind === 'run' && j.state === 'running' && /^generation 1\//.test(j.stage)), kGaMs);
  await page.getByTestId('opt-pause').click({ timeout: kStepMs });
  await until('the paused run', async () => !(await page.getByTestId('opt-run').isDisabled()) && (await run(page)).status === 'cancelled', kGaMs);
  const stored = (await run(page)).generations;
  assert.equal(stored.length, 1, 'the pause stopped the run after its first generation');
  await until('a point on the fitness plot', async () => Number(await attr(page, 'opt-plot-fitness', 'data-points')) >= 1);
  // The gallery's thumbnails render while the run is paused.
  await until('the first genome\'s thumbnail', async () => (await attr(page, 'opt-thumb-0', 'data-state')) === 'ready', kGaMs);
  await page.getByTestId('opt-thumb-0').scrollIntoViewIfNeeded();
  const thumb = await viewVariance(page, await page.screenshot(), 'opt-thumb-0');
  assert.ok(thumb > 4, `the first genome's thumbnail is blank (pixel variance ${thumb.toFixed(2)})`);
  await page.getByTestId('opt-rating-0').fill('0.9');
  await page.getByTestId('opt-send-ratings').click();
  await until('the rating recorded by the server', async () =>
    (await getJson(page, '/api/v1/runs/e2e-ga/ratings')).ratings.some((r) => r.generation === 0 && r.genome === 0 && r.rating === 0.9));
});

step('optimise', async (page) => {
  await page.getByTestId('opt-resume').click();
  await until('two generations on the fitness plot', async () => Number(await attr(page, 'opt-plot-fitness', 'data-points')) >= 2, kGaMs);
  await until('the run to end', async () => !(await page.getByTestId('opt-run').isDisabled()), kGaMs);
  assert.equal((await run(page)).status, 'finished');
});

// Fig. 8: the best phenotype's hull against the target's, with the shortest-distance segments.
step('fig8', async (page) => {
  await page.getByTestId('opt-show-best').click();
  await until('the best phenotype\'s segments', async () => Number(await attr(page, 'opt-best-readout', 'data-segments')) > 0, kGaMs);
});

// The time strip (Fig. 5): a click on another state's thumbnail opens it. And the page fits
// 1280×800 without scrolling sideways.
step('time-strip', async (page) => {
  const thumbs = page.getByTestId('time-strip').locator('button.thumb');
  assert.ok((await thumbs.count()) >= 2, 'the strip shows every state');
  const before = await getJson(page, '/api/v1/session');
  let other = 0;
  while ((await thumbs.nth(other).getAttribute('class')).includes('active')) ++other;
  await thumbs.nth(other).click();
  await until('the clicked state to open', async () => (await thumbs.nth(other).getAttribute('class')).includes('active'));
  await until('its view to load', async () => !(await page.getByTestId('view-loading').isVisible()));
  await until('the session to follow', async () => JSON.stringify((await getJson(page, '/api/v1/session')).state) !== JSON.stringify(before.state));
  const width = await page.evaluate(() => document.documentElement.scrollWidth);
  assert.ok(width <= 1280, `the page fits 1280 px wide (it is ${width})`);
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
    for (const f of ['mock-experiment.json', 'mock-experiment-scene.json']) copyFileSync(join(repo, 'scenes', f), join(demo, f));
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
