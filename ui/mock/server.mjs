// A development stand-in for `boodle serve`: API v1 as tools' API plan describes it, over
// synthetic data (an ellipsoid of voxels per state), plus the WebSocket stream with job events,
// simulation events and BFRM frames. It serves ../dist like the real server. It exists to develop
// and smoke-test the UI without the C++ server; the real server is the reference, and the
// end-to-end suite runs against it. No dependencies: node:http and a minimal WebSocket writer.
//
//   node mock/server.mjs [--port 8765] [--voxels N] [--cells N]   then open http://127.0.0.1:8765/
// --voxels: about N voxels in the first state (1000000 for the 1 M-voxel check); --cells: cells
// of a simulation created from a state without cells (12500 cells = 100 k particles).

import { createHash } from 'node:crypto';
import { createServer } from 'node:http';
import { readFile } from 'node:fs/promises';
import { extname, join, normalize } from 'node:path';
import { fileURLToPath } from 'node:url';

const port = Number(process.argv[process.argv.indexOf('--port') + 1] || 8765) || 8765;
const dist = fileURLToPath(new URL('../dist/', import.meta.url));
const arg = (name, fallback) => { const i = process.argv.indexOf(name); return i > 0 ? Number(process.argv[i + 1]) : fallback; };
const kPitch = 20; // µm between voxels
// The ellipsoid (r, r, 0.7 r) holds about 2.93 r³ / pitch³ voxels.
const firstPitch = Math.cbrt((2.93 * 300 ** 3) / arg('--voxels', 2.93 * 300 ** 3 / kPitch ** 3));
const simCells = arg('--cells', 200);

// ---- synthetic states ---------------------------------------------------------------------------

function makeState(index, pitch = kPitch) {
  const r = 300 + 40 * index;
  const pos = [], grey = [];
  for (let x = -r; x <= r; x += pitch)
    for (let y = -r; y <= r; y += pitch)
      for (let z = -0.7 * r; z <= 0.7 * r; z += pitch) {
        const d = (x / r) ** 2 + (y / r) ** 2 + (z / (0.7 * r)) ** 2;
        if (d > 1) continue;
        pos.push(x, y, z);
        grey.push(40 + 160 * (1 - d) + 20 * Math.sin(x / 50));
      }
  return { index, r, pos: Float32Array.from(pos), grey: Float32Array.from(grey), sets: {}, selections: {}, cells: [], nextCell: 1 };
}

const project = { name: 'mock', series: { demo: [makeState(0, firstPitch), makeState(1), makeState(2)] }, times: [0, 12, 24] };
const stateOf = (series, index) => project.series[decodeURIComponent(series)]?.find((s) => s.index === Number(index));
const count = (st) => st.grey.length;
const at = (st, i) => [st.pos[3 * i], st.pos[3 * i + 1], st.pos[3 * i + 2]];
const cellTypes = [{ name: 'epithelial', radius_um: 14, particles: 12, parameters: {} }, { name: 'mesenchymal', radius_um: 12, particles: 8, parameters: {} }];

// ---- binary encoders (the documented layouts) ---------------------------------------------------

function cloud(st, max) {
  const total = count(st), stride = Math.ceil(total / Math.max(1, max)), n = Math.ceil(total / stride);
  const b = Buffer.alloc(32 + n * 20);
  b.write('BCLD', 0); b.writeUInt32LE(1, 4); b.writeUInt32LE(n, 8); b.writeUInt32LE(total, 12);
  let lo = Infinity, hi = -Infinity;
  for (const g of st.grey) { lo = Math.min(lo, g); hi = Math.max(hi, g); }
  b.writeFloatLE(lo, 16); b.writeFloatLE(hi, 20); b.writeUInt32LE(stride, 24);
  for (let k = 0, i = 0; i < total; i += stride, ++k) {
    for (let c = 0; c < 3; ++c) b.writeFloatLE(st.pos[3 * i + c], 32 + 12 * k + 4 * c);
    b.writeFloatLE(st.grey[i], 32 + 12 * n + 4 * k);
    b.writeUInt32LE(i, 32 + 16 * n + 4 * k);
  }
  return b;
}

function sphereMesh(rx, ry, rz, cx = 0, cy = 0, cz = 0, seg = 24) {
  const v = [], t = [];
  for (let i = 0; i <= seg; ++i)
    for (let j = 0; j <= seg; ++j) {
      const th = (Math.PI * i) / seg, ph = (2 * Math.PI * j) / seg;
      v.push([cx + rx * Math.sin(th) * Math.cos(ph), cy + ry * Math.sin(th) * Math.sin(ph), cz + rz * Math.cos(th)]);
    }
  for (let i = 0; i < seg; ++i)
    for (let j = 0; j < seg; ++j) {
      const a = i * (seg + 1) + j, b = a + seg + 1;
      t.push([a, b, a + 1], [b, b + 1, a + 1]);
    }
  return { vertices: v, triangles: t };
}

function mesh(st) {
  const m = sphereMesh(st.r, st.r, 0.7 * st.r);
  const b = Buffer.alloc(16 + m.vertices.length * 12 + m.triangles.length * 12);
  b.write('BMSH', 0); b.writeUInt32LE(1, 4); b.writeUInt32LE(m.vertices.length, 8); b.writeUInt32LE(m.triangles.length, 12);
  let o = 16;
  for (const p of m.vertices) for (const c of p) { b.writeFloatLE(c, o); o += 4; }
  for (const tr of m.triangles) for (const c of tr) { b.writeUInt32LE(c, o); o += 4; }
  return b;
}

function thumbnail(st, size) {
  const b = Buffer.alloc(16 + size * size);
  b.write('BIMG', 0); b.writeUInt32LE(1, 4); b.writeUInt32LE(size, 8); b.writeUInt32LE(size, 12);
  const scale = 800 / size;
  for (let y = 0; y < size; ++y)
    for (let x = 0; x < size; ++x) {
      const px = (x - size / 2) * scale, py = (y - size / 2) * scale;
      const d = (px / st.r) ** 2 + (py / (0.7 * st.r)) ** 2;
      b[16 + y * size + x] = d > 1 ? 0 : Math.round(255 * (1 - d * 0.6));
    }
  return b;
}

function frameBuffer(cells, step, timeS) {
  const particles = cells.reduce((n, c) => n + c.particles.length, 0);
  const b = Buffer.alloc(56 + particles * 12 + cells.length * 16);
  b.write('BFRM', 0); b.writeUInt32LE(1, 4); b.writeUInt32LE(0, 8); b.writeUInt32LE(step, 12); b.writeFloatLE(timeS, 16);
  b.writeUInt32LE(cells.length, 20); b.writeUInt32LE(particles, 24); b.writeUInt32LE(1, 28);
  for (let c = 0; c < 3; ++c) b.writeFloatLE(1, 44 + 4 * c);
  let o = 56;
  for (const cell of cells) for (const p of cell.particles) for (const v of p) { b.writeFloatLE(v, o); o += 4; }
  let first = 0;
  for (const cell of cells) {
    b.writeUInt32LE(first, o); b.writeUInt32LE(cell.type, o + 4); b.writeFloatLE(cell.stress, o + 8); b.writeFloatLE(cell.field, o + 12);
    first += cell.particles.length; o += 16;
  }
  return b;
}

// ---- the stream ---------------------------------------------------------------------------------

const sockets = new Set();

function wsSend(socket, data, binary) {
  const payload = Buffer.isBuffer(data) ? data : Buffer.from(data);
  const n = payload.length;
  const head = n < 126 ? Buffer.from([binary ? 0x82 : 0x81, n]) : n < 65536 ? Buffer.alloc(4) : Buffer.alloc(10);
  if (n >= 126) {
    head[0] = binary ? 0x82 : 0x81;
    if (n < 65536) { head[1] = 126; head.writeUInt16BE(n, 2); } else { head[1] = 127; head.writeBigUInt64BE(BigInt(n), 2); }
  }
  socket.write(Buffer.concat([head, payload]));
}

const publish = (event) => { for (const s of sockets) wsSend(s, JSON.stringify(event), false); };
const publishFrame = (buf) => { for (const s of sockets) if (s.writableLength < 4e6) wsSend(s, buf, true); };

// ---- jobs ---------------------------------------------------------------------------------------

const jobs = new Map();
let nextJob = 1;

function startJob(kind, stages, result, { stepMs = 60, onStep } = {}) {
  const job = { id: `job-${nextJob++}`, kind, state: 'running', stage: '', fraction: 0 };
  jobs.set(job.id, job);
  publish({ type: 'job', ...job });
  let s = 0, k = 0;
  const timer = setInterval(() => {
    if (job.cancel) { clearInterval(timer); Object.assign(job, { state: 'cancelled', error: { code: 'cancelled', message: `${kind} cancelled` } }); return publish({ type: 'job', ...job }); }
    if (s >= stages.length) { clearInterval(timer); Object.assign(job, { state: 'done', fraction: 1, result: typeof result === 'function' ? result() : result }); return publish({ type: 'job', ...job }); }
    job.stage = stages[s]; job.fraction = k / 5;
    onStep?.(s, k);
    publish({ type: 'job', ...job });
    if (++k > 5) { k = 0; ++s; }
  }, stepMs);
  return job.id;
}

// ---- handlers -----------------------------------------------------------------------------------

class HttpError extends Error {
  constructor(status, code, where, what, expected = '') { super(what); Object.assign(this, { status, code, where, what, expected }); }
}
const notFound = (where) => new HttpError(404, 'not_found', where, 'no such thing');
const json = (res, body, status = 200) => { res.writeHead(status, { 'Content-Type': 'application/json' }); res.end(JSON.stringify(body)); };
const bin = (res, buf) => { res.writeHead(200, { 'Content-Type': 'application/octet-stream', 'Content-Length': buf.length }); res.end(buf); };

function catalogue() {
  return {
    project: '/projects/mock',
    catalogue: { project: { name: 'mock', path: '/projects/mock' }, series: Object.entries(project.series).map(([name, states]) => ({ name, states: states.map((s) => ({ index: s.index, time_h: project.times[s.index] ?? null, label: '', scan: { stats: { kept_voxels: count(s) } } })) })) },
  };
}

function pick(st, o, d) {
  // Ray against the ellipsoid, then the voxel nearest the hit.
  const sz = 0.7;
  const O = [o[0] / st.r, o[1] / st.r, o[2] / (sz * st.r)], D = [d[0] / st.r, d[1] / st.r, d[2] / (sz * st.r)];
  const a = D[0] ** 2 + D[1] ** 2 + D[2] ** 2, b = 2 * (O[0] * D[0] + O[1] * D[1] + O[2] * D[2]), c = O[0] ** 2 + O[1] ** 2 + O[2] ** 2 - 1;
  const disc = b * b - 4 * a * c;
  if (disc < 0) return { hit: false, voxel: 0, position_um: [0, 0, 0], grey: 0, distance_um: 0 };
  const t = (-b - Math.sqrt(disc)) / (2 * a);
  const p = [o[0] + t * d[0], o[1] + t * d[1], o[2] + t * d[2]];
  let best = 0, bd = Infinity;
  for (let i = 0; i < count(st); ++i) { const q = at(st, i), dd = (q[0] - p[0]) ** 2 + (q[1] - p[1]) ** 2 + (q[2] - p[2]) ** 2; if (dd < bd) { bd = dd; best = i; } }
  return { hit: true, voxel: best, position_um: at(st, best), grey: st.grey[best], distance_um: t };
}

function setOf(st, name) {
  return (st.sets[name] ??= { name, next_id: 1, landmarks: [], undo: [], redo: [] });
}
const setJson = (s) => ({ name: s.name, next_id: s.next_id, landmarks: s.landmarks });
const editResult = (s) => ({ set: setJson(s), undo_depth: s.undo.length, redo_depth: s.redo.length });

function editLandmarks(set, b) {
  const snapshot = JSON.stringify(set.landmarks);
  const find = () => { const l = set.landmarks.find((x) => x.id === b.id); if (!l) throw new HttpError(404, 'not_found', `landmark ${b.id}`, 'no such landmark'); return l; };
  switch (b.op) {
    case 'add': set.landmarks.push({ id: set.next_id++, label: b.label ?? `L${set.next_id}`, kind: 'point', points_um: [b.position_um], visible: true }); break;
    case 'move': find().points_um = [b.position_um]; break;
    case 'rename': find().label = b.new_label; break;
    case 'remove': set.landmarks = set.landmarks.filter((x) => x.id !== b.id); break;
    case 'show': case 'hide': for (const l of b.all ? set.landmarks : [find()]) l.visible = b.op === 'show'; break;
    default: throw new HttpError(400, 'invalid_argument', 'request body#/op', `unknown op "${b.op}"`, 'add, move, rename, remove, show or hide');
  }
  set.undo.push(snapshot);
  set.redo = [];
}

function selectVoxels(st, b) {
  const lms = Object.values(st.sets).find((s) => s.name === (b.set ?? 'landmarks'))?.landmarks ?? [];
  const chosen = (b.landmarks?.length ? lms.filter((l) => b.landmarks.includes(l.id)) : lms).map((l) => l.points_um[0]);
  const out = new Set();
  const n = count(st);
  if (b.mode === 'sphere') {
    if (!(b.radius_um > 0)) throw new HttpError(400, 'invalid_argument', 'request body#/radius_um', 'not positive', 'a radius > 0 µm');
    for (let i = 0; i < n; ++i) { const q = at(st, i); if (chosen.some((p) => Math.hypot(q[0] - p[0], q[1] - p[1], q[2] - p[2]) <= b.radius_um)) out.add(i); }
  } else if (b.mode === 'knn') {
    for (const p of chosen) {
      const d = Array.from({ length: n }, (_, i) => { const q = at(st, i); return [Math.hypot(q[0] - p[0], q[1] - p[1], q[2] - p[2]), i]; }).sort((x, y) => x[0] - y[0]);
      for (const [, i] of d.slice(0, b.k)) out.add(i);
    }
  } else if (b.mode === 'polygon') {
    const v = b.view_dir, pins = b.pins_um;
    const up = Math.abs(v[2]) < 0.9 ? [0, 0, 1] : [1, 0, 0];
    const cross = (a, c) => [a[1] * c[2] - a[2] * c[1], a[2] * c[0] - a[0] * c[2], a[0] * c[1] - a[1] * c[0]];
    const u = cross(v, up), w = cross(v, u);
    const proj = (p) => [p[0] * u[0] + p[1] * u[1] + p[2] * u[2], p[0] * w[0] + p[1] * w[1] + p[2] * w[2]];
    const poly = pins.map(proj);
    for (let i = 0; i < n; ++i) {
      const [x, y] = proj(at(st, i));
      let inside = false;
      for (let a = 0, c = poly.length - 1; a < poly.length; c = a++)
        if ((poly[a][1] > y) !== (poly[c][1] > y) && x < ((poly[c][0] - poly[a][0]) * (y - poly[a][1])) / (poly[c][1] - poly[a][1]) + poly[a][0]) inside = !inside;
      if (inside) out.add(i);
    }
  } else {
    const A = st.selections[b.a], B = st.selections[b.b];
    if (!A || !B) throw new HttpError(404, 'not_found', `selection ${A ? b.b : b.a}`, 'no such selection');
    const sb = new Set(B.voxels);
    const sa = new Set(A.voxels);
    if (b.mode === 'union') for (const x of [...A.voxels, ...B.voxels]) out.add(x);
    if (b.mode === 'intersection') for (const x of A.voxels) if (sb.has(x)) out.add(x);
    if (b.mode === 'difference') for (const x of sa) if (!sb.has(x)) out.add(x);
  }
  const voxels = [...out].sort((x, y) => x - y);
  const mean = voxels.length ? voxels.reduce((s, i) => s + st.grey[i], 0) / voxels.length : 0;
  return { name: b.name, landmark_set: b.set ?? '', spec: { mode: b.mode }, stats: { voxel_count: voxels.length, mean_grey: mean, per_source: [] }, voxels };
}

function populate(st, b) {
  const sel = st.selections[b.selection];
  if (!sel) throw new HttpError(404, 'not_found', `selection ${b.selection}`, 'no such selection');
  const radius = b.radius_um ?? 30;
  const placed = [];
  for (const i of sel.voxels) {
    const p = at(st, i);
    if (placed.some((c) => Math.hypot(c.position_um[0] - p[0], c.position_um[1] - p[1], c.position_um[2] - p[2]) < 2 * radius)) continue;
    placed.push({ type: b.type || (st.grey[i] > 140 ? 'epithelial' : 'mesenchymal'), position_um: p });
    if (b.count && placed.length >= b.count) break;
  }
  const per_type = {};
  for (const c of placed) per_type[c.type] = (per_type[c.type] ?? 0) + 1;
  if (b.preview) return { selection: b.selection, cells: placed, per_type, expected_cells: placed.length };
  if (!b.keep) st.cells = st.cells.filter((c) => c.selection !== b.selection);
  for (const c of placed) st.cells.push({ id: st.nextCell++, ...c, radius_um: radius / 2, particles: 8, selection: b.selection, manual: false });
  return { selection: b.selection, cells: placed.length, per_type, expected_cells: placed.length };
}

// ---- the simulation -----------------------------------------------------------------------------

let sim = { status: 'none', step: 0, time_s: 0, cells: 0, particles: 0, steps_per_s: 0, speed: null, history: [], world: [], timer: null };

function simStatus(withHistory) {
  const { world: _w, timer: _t, history, ...s } = sim;
  return withHistory ? { ...s, history } : { ...s, last: history[history.length - 1] ?? null };
}

function simTick(steps = 1) {
  for (let k = 0; k < steps; ++k) {
    sim.step++; sim.time_s += 0.01;
    for (const c of sim.world) {
      c.stress = Math.abs(Math.sin(sim.step / 40 + c.phase)) * 2;
      c.field = Math.sin(c.centre[0] / 100 + sim.step / 30);
      const s = 1 + 0.2 * Math.sin(sim.step / 25 + c.phase);
      c.particles = c.offsets.map((o) => [c.centre[0] + o[0] * s, c.centre[1] + o[1] * s, c.centre[2] + o[2] * s]);
    }
    if (sim.step % 50 === 0 && sim.world.length < 4000) {
      const parent = sim.world[sim.step % sim.world.length];
      if (parent) sim.world.push({ ...parent, centre: parent.centre.map((v) => v + 15 * (Math.random() - 0.5)), phase: Math.random() * 6 });
    }
  }
  sim.cells = sim.world.length;
  sim.particles = sim.world.reduce((n, c) => n + c.offsets.length, 0);
  const mean = sim.world.reduce((s, c) => s + c.stress, 0) / Math.max(1, sim.cells);
  sim.history.push({ step: sim.step, time_s: sim.time_s, cells: sim.cells, mean_stress: mean, max_stress: Math.max(0, ...sim.world.map((c) => c.stress)) });
  if (sim.history.length > 500) sim.history = sim.history.filter((_, i) => i % 2 === 0);
  publishFrame(frameBuffer(sim.world, sim.step, sim.time_s));
}

let lastEvent = 0;
function simRun() {
  clearInterval(sim.timer);
  sim.timer = setInterval(() => {
    simTick(1);
    sim.steps_per_s = 30;
    if (Date.now() - lastEvent > 250) { lastEvent = Date.now(); publish({ type: 'simulation', ...simStatus(false) }); }
  }, 33);
}

function simCreate(b) {
  const st = stateOf(b.state.series, b.state.index);
  if (!st) throw notFound(`state ${b.state.series}/${b.state.index}`);
  clearInterval(sim.timer);
  const source = st.cells.length ? st.cells : Array.from({ length: simCells }, (_, i) => ({ type: cellTypes[i % 2].name, position_um: at(st, Math.floor((i * 7919) % count(st))) }));
  const world = source.map((c) => ({
    type: Math.max(0, cellTypes.findIndex((t) => t.name === c.type)), centre: c.position_um, phase: Math.random() * 6, stress: 0, field: 0,
    offsets: Array.from({ length: 8 }, (_, k) => [8 * Math.cos(k), 8 * Math.sin(k), 6 * ((k % 3) - 1)]), particles: [],
  }));
  sim = { status: 'ready', step: 0, time_s: 0, cells: world.length, particles: world.length * 8, steps_per_s: 0, speed: null, history: [], world, timer: null };
  simTick(0);
  publish({ type: 'simulation', ...simStatus(false) });
  return simStatus(true);
}

// ---- GA runs ------------------------------------------------------------------------------------

const runs = new Map();

function runJob(name, total) {
  const run = runs.get(name);
  const stages = Array.from({ length: total - run.generations.length }, (_, i) => `generation ${run.generations.length + i}`);
  const jobId = startJob('optimise', stages, () => { run.status = 'done'; return { run: name }; }, {
    stepMs: 80,
    onStep: (s, k) => {
      if (k !== 5) return;
      const g = run.generations.length;
      const genomes = Array.from({ length: 8 }, (_, i) => ({ bits: '0101', fitness: Math.random() * 0.3 + g * 0.1, targets: [{ time_s: 20, cells: 200 + 30 * i }, { time_s: 40, cells: 300 + 40 * i }], values: {} }));
      const best = genomes.reduce((bi, x, i) => (x.fitness > genomes[bi].fitness ? i : bi), 0);
      const mean = genomes.reduce((a, x) => a + x.fitness, 0) / genomes.length;
      run.generations.push({ generation: g, best_fitness: genomes[best].fitness, mean_fitness: mean, best, genomes });
      run.generations_done = g + 1;
      publish({ type: 'generation', run: name, generation: g, best: genomes[best].fitness, mean });
    },
  });
  run.job = jobId;
  run.status = 'running';
  return jobId;
}

// ---- routing ------------------------------------------------------------------------------------

async function body(req) {
  let text = '';
  for await (const chunk of req) text += chunk;
  if (!text) return {};
  try { const j = JSON.parse(text); if (j && typeof j === 'object' && !Array.isArray(j)) return j; } catch {}
  throw new HttpError(400, 'invalid_argument', 'request body', 'not a JSON object', 'a JSON object');
}

let session = {};

async function api(req, res, url) {
  const p = url.pathname.slice('/api/v1'.length).split('/').filter(Boolean).map(decodeURIComponent);
  const m = req.method;
  const b = m === 'GET' || m === 'DELETE' ? {} : await body(req);
  if (p[0] === 'version') return json(res, { version: 'mock', api: 1 });
  if (p[0] === 'project') return json(res, catalogue());
  if (p[0] === 'session') { if (m === 'PUT') { session = b; return json(res, { saved: true }); } return json(res, session); }
  if (p[0] === 'save') return json(res, { saved: true, project: '/projects/mock' });
  if (p[0] === 'jobs' && p[1]) { const j = jobs.get(p[1]); if (!j) throw notFound(`job ${p[1]}`); if (p[2] === 'cancel') { j.cancel = true; return json(res, j, 202); } return json(res, j); }
  if (p[0] === 'jobs') return json(res, [...jobs.values()]);
  if (p[0] === 'browse') {
    const path = url.searchParams.get('path') || '/data';
    if (!path.startsWith('/data')) throw new HttpError(400, 'invalid_argument', path, 'outside the allowed roots', 'a path under /data');
    const entries = path === '/data' ? [{ name: 'chick-e3', kind: 'dir', format: 'dicom' }, { name: 'phantom.nrrd', kind: 'file', format: 'nrrd' }, { name: 'landmarks.fcsv', kind: 'file', format: null }, { name: 'experiment.json', kind: 'file', format: null }] : [];
    return json(res, { path, parent: path === '/data' ? null : '/data', roots: ['/data'], entries });
  }
  if (p[0] === 'import') {
    const series = b.series || 'demo', index = Number(b.index ?? 0);
    const cached = project.imported?.has(b.path) ?? false;
    (project.imported ??= new Set()).add(b.path);
    const id = startJob('import', ['read', 'segment', 'components', 'downsample', 'outliers', 'mesh', 'store'], () => {
      const list = (project.series[series] ??= []);
      if (!list.some((s) => s.index === index)) { list.push(makeState(index)); list.sort((x, y) => x.index - y.index); }
      if (b.time_h !== undefined) project.times[index] = b.time_h;
      return { cached, series, index, kept_voxels: count(stateOf(series, index)), seconds: cached ? 0.1 : 2.4 };
    }, { stepMs: cached ? 10 : 60 });
    return json(res, { job: id }, 202);
  }
  if (p[0] === 'pick') { const st = stateOf(b.state.series, b.state.index); if (!st) throw notFound('state'); return json(res, pick(st, b.origin_um, b.direction)); }
  if (p[0] === 'simulation') {
    if (!p[1] && m === 'GET') return json(res, simStatus(true));
    if (!p[1]) return json(res, simCreate(b));
    if (sim.status === 'none') throw new HttpError(409, 'conflict', 'simulation', 'no simulation', 'POST /api/v1/simulation first');
    if (p[1] === 'start') { sim.status = 'running'; simRun(); }
    if (p[1] === 'pause') { sim.status = 'paused'; clearInterval(sim.timer); }
    if (p[1] === 'stop') { sim.status = 'finished'; clearInterval(sim.timer); }
    if (p[1] === 'step') { simTick(b.steps ?? 1); sim.status = 'paused'; }
    publish({ type: 'simulation', ...simStatus(false) });
    return json(res, simStatus(false));
  }
  if (p[0] === 'runs') {
    if (!p[1] && m === 'GET') return json(res, [...runs.values()].map(({ name, status, generations_done }) => ({ name, status, generations_done })));
    if (!p[1]) {
      if (runs.has(b.name) && !b.replace) throw new HttpError(409, 'conflict', `run '${b.name}'`, 'a run of this name exists', 'a new name, or replace');
      runs.set(b.name, { name: b.name, status: 'running', generations_done: 0, generations: [], total: b.generations ?? 5, experiment: { targets: [{ time_s: 20, cells: 400 }, { time_s: 40, cells: 600 }] } });
      return json(res, { job: runJob(b.name, runs.get(b.name).total) }, 202);
    }
    const run = runs.get(p[1]);
    if (!run) throw notFound(`run '${p[1]}'`);
    if (p[2] === 'resume') return json(res, { job: runJob(p[1], run.total) }, 202);
    if (p[2] === 'ratings') return json(res, { accepted: b.ratings?.length ?? 0 });
    if (p[2] === 'best') {
      const segs = (a, c) => Array.from({ length: 12 }, (_, i) => { const t = (2 * Math.PI * i) / 12; return [[a * Math.cos(t), a * Math.sin(t), 0], [c * Math.cos(t) + 60, c * Math.sin(t), 0]]; });
      return json(res, { targets: [20, 40].map((time_s, i) => ({ time_s, F: 0.4 + 0.2 * i, d: 30 - 10 * i, cells: 400 + 200 * i, hull: sphereMesh(250 + 30 * i, 200, 150, 0, 0, 0, 10), target_hull: sphereMesh(280 + 30 * i, 220, 160, 60, 0, 0, 10), segments: segs(250 + 30 * i, 280 + 30 * i) })) });
    }
    const { job: _j, total: _t, ...detail } = run;
    return json(res, detail);
  }
  if (p[0] === 'states') {
    const st = stateOf(p[1], p[2]);
    if (!st) throw notFound(`state ${p[1]}/${p[2]}`);
    const rest = p.slice(3);
    if (!rest.length) return json(res, { series: p[1], index: st.index, stats: { kept_voxels: count(st), bounds_um: [[-st.r, -st.r, -0.7 * st.r], [st.r, st.r, 0.7 * st.r]] } });
    if (rest[0] === 'cloud') return bin(res, cloud(st, Number(url.searchParams.get('max_points') ?? 1e6)));
    if (rest[0] === 'mesh') return bin(res, mesh(st));
    if (rest[0] === 'thumbnail') return bin(res, thumbnail(st, Number(url.searchParams.get('size') ?? 96)));
    if (rest[0] === 'cell-types') return json(res, cellTypes);
    if (rest[0] === 'cells' && rest[1] === 'remove') { const before = st.cells.length; st.cells = b.all ? [] : st.cells.filter((c) => !(b.ids ?? []).includes(c.id)); return json(res, { removed: before - st.cells.length }); }
    if (rest[0] === 'cells' && m === 'POST') {
      const pos = b.voxel !== undefined ? at(st, b.voxel) : b.at_um;
      const type = cellTypes.find((t) => t.name === b.type);
      if (!type) throw new HttpError(400, 'invalid_argument', 'request body#/type', `unknown cell type "${b.type}"`, cellTypes.map((t) => t.name).join(', '));
      const cell = { id: st.nextCell++, type: b.type, position_um: pos, radius_um: type.radius_um, particles: type.particles, manual: true, selection: '' };
      st.cells.push(cell);
      return json(res, cell);
    }
    if (rest[0] === 'cells') return json(res, st.cells);
    if (rest[0] === 'populate') return json(res, populate(st, b));
    if (rest[0] === 'landmarks' && !rest[1]) return json(res, Object.values(st.sets).map((s) => ({ name: s.name, landmarks: s.landmarks.length, undo_depth: s.undo.length, redo_depth: s.redo.length, updated_utc: '' })));
    if (rest[0] === 'landmarks') {
      const set = setOf(st, rest[1]);
      if (!rest[2]) return json(res, setJson(set));
      if (rest[2] === 'edit') { editLandmarks(set, b); return json(res, editResult(set)); }
      if (rest[2] === 'undo' || rest[2] === 'redo') {
        const [from, to] = rest[2] === 'undo' ? [set.undo, set.redo] : [set.redo, set.undo];
        if (!from.length) throw new HttpError(409, 'conflict', `landmark set ${set.name}`, `nothing to ${rest[2]}`);
        to.push(JSON.stringify(set.landmarks));
        set.landmarks = JSON.parse(from.pop());
        return json(res, editResult(set));
      }
      if (rest[2] === 'import') {
        if (b.replace) set.landmarks = [];
        for (let i = 0; i < 4; ++i) set.landmarks.push({ id: set.next_id++, label: `imported-${i + 1}`, kind: 'point', points_um: [at(st, (i * 9973) % count(st))], visible: true });
        return json(res, { ...setJson(set), warnings: [] });
      }
    }
    if (rest[0] === 'selections') {
      if (m === 'DELETE') { delete st.selections[rest[1]]; return json(res, { deleted: true }); }
      if (rest[1]) { const s = st.selections[rest[1]]; if (!s) throw notFound(`selection ${rest[1]}`); return json(res, s); }
      if (m === 'GET') return json(res, Object.values(st.selections).map(({ voxels: _v, ...info }) => info));
      const result = selectVoxels(st, b);
      if (b.preview) return json(res, result);
      if (st.selections[b.name] && !b.replace) throw new HttpError(409, 'conflict', `selection ${b.name}`, 'exists', 'a new name, or replace');
      st.selections[b.name] = result;
      const { voxels: _v, ...info } = result;
      return json(res, info);
    }
  }
  throw notFound(`${m} ${url.pathname}`);
}

const kTypes = { '.html': 'text/html', '.js': 'text/javascript', '.css': 'text/css', '.svg': 'image/svg+xml', '.png': 'image/png' };

const server = createServer(async (req, res) => {
  const url = new URL(req.url, `http://${req.headers.host}`);
  try {
    if (url.pathname.startsWith('/api/v1/')) return await api(req, res, url);
    const file = normalize(join(dist, url.pathname === '/' ? 'index.html' : url.pathname));
    if (!file.startsWith(dist)) throw notFound(url.pathname);
    const data = await readFile(file).catch(() => { throw notFound(url.pathname); });
    res.writeHead(200, { 'Content-Type': kTypes[extname(file)] ?? 'application/octet-stream' });
    res.end(data);
  } catch (e) {
    const err = e instanceof HttpError ? e : new HttpError(500, 'internal', 'mock', String(e?.stack ?? e));
    json(res, { error: { code: err.code, where: err.where, what: err.what, expected: err.expected, message: `${err.where}: ${err.what}${err.expected ? ` (expected ${err.expected})` : ''}` } }, err.status);
  }
});

server.on('upgrade', (req, socket) => {
  if (!req.url.startsWith('/api/v1/stream')) return socket.destroy();
  const accept = createHash('sha1').update(req.headers['sec-websocket-key'] + '258EAFA5-E914-47DA-95CA-C5AB0DC85B11').digest('base64');
  socket.write(`HTTP/1.1 101 Switching Protocols\r\nUpgrade: websocket\r\nConnection: Upgrade\r\nSec-WebSocket-Accept: ${accept}\r\n\r\n`);
  sockets.add(socket);
  socket.on('data', (d) => { if ((d[0] & 0x0f) === 8) socket.end(); });
  socket.on('close', () => sockets.delete(socket));
  socket.on('error', () => sockets.delete(socket));
});

server.listen(port, '127.0.0.1', () => console.log(`mock boodle serve: http://127.0.0.1:${server.address().port}/`));
