// The 3D view: one three.js scene in world coordinates = LPS µm, so a pick ray, a landmark and a
// voxel need no conversion between the server and the screen. It renders on demand (a change of
// the camera or of a layer), never in a busy loop. Layers:
//   cloud      THREE.Points, grey ramp, threshold in the shader (the slider needs no re-upload)
//   mesh       the tissue surface, semi-transparent
//   landmarks  labelled spheres (CSS2D labels)
//   cells      the stored cells as instanced spheres coloured by type (set once per load)
//   preview    the cells a populate preview would place, as points
//   frame      simulation particles: one THREE.Points whose dynamic BufferAttributes are updated in
//              place (grown by doubling, no per-particle matrices). The frames drawn go to the
//              container's data-frames; with `measure` (a page opened with ?perf=1, as
//              bench/ui_perf.mjs opens it) the time from a frame's setFrame to the end of its
//              renderNow (drawing finished: gl.finish, which stalls the GPU pipeline, so only
//              then) goes to data-render-ms.
//   fig8       the best phenotype's hull, the target hull and the shortest-distance segments

import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import { CSS2DObject, CSS2DRenderer } from 'three/addons/renderers/CSS2DRenderer.js';
import { VoxelLookup, type Cloud, type Frame, type Mesh } from './binary';
import { colourFrame, greyColour, kSelectionColour, typeColour, type ColourMode } from './colour';
import type { CameraPose } from './session';
import type { HullJson } from './api';

export type { ColourMode };

export interface Ray {
  origin_um: [number, number, number];
  direction: [number, number, number];
}

export interface LandmarkMarker {
  id: number;
  label: string;
  position: [number, number, number];
  visible: boolean;
  selected: boolean;
}

const kVertex = /* glsl */ `
  attribute vec3 rgb;
  attribute float grey;
  uniform float sizeUm;
  uniform float projScale;
  uniform float threshold;
  varying vec3 vRgb;
  void main() {
    vRgb = rgb;
    vec4 mv = modelViewMatrix * vec4(position, 1.0);
    gl_Position = projectionMatrix * mv;
    gl_PointSize = clamp(sizeUm * projScale / max(-mv.z, 1e-3), 1.5, 64.0);
  #ifdef USE_THRESHOLD
    if (grey < threshold) gl_Position = vec4(2.0, 2.0, 2.0, 1.0);  // outside the clip volume
  #endif
  }`;

const kFragment = /* glsl */ `
  uniform float opacity;
  varying vec3 vRgb;
  void main() {
    vec2 d = gl_PointCoord - 0.5;
    if (dot(d, d) > 0.25) discard;
    float shade = 1.0 - 0.5 * dot(d, d);  // a hint of roundness
    gl_FragColor = vec4(vRgb * shade, opacity);
  }`;

function pointsMaterial(sizeUm: number, threshold: boolean): THREE.ShaderMaterial {
  return new THREE.ShaderMaterial({
    vertexShader: kVertex,
    fragmentShader: kFragment,
    uniforms: { sizeUm: { value: sizeUm }, projScale: { value: 400 }, threshold: { value: -Infinity }, opacity: { value: 1 } },
    defines: threshold ? { USE_THRESHOLD: '' } : {},
  });
}

/** The box around xyz triples. */
export function boundsOf(xyz: ArrayLike<number>): THREE.Box3 {
  const box = new THREE.Box3();
  if (xyz.length < 3) return box;
  let x0 = Infinity, y0 = Infinity, z0 = Infinity, x1 = -Infinity, y1 = -Infinity, z1 = -Infinity;
  for (let i = 0; i + 2 < xyz.length; i += 3) {
    const x = xyz[i], y = xyz[i + 1], z = xyz[i + 2];
    if (x < x0) x0 = x;
    if (x > x1) x1 = x;
    if (y < y0) y0 = y;
    if (y > y1) y1 = y;
    if (z < z0) z0 = z;
    if (z > z1) z1 = z;
  }
  box.min.set(x0, y0, z0);
  box.max.set(x1, y1, z1);
  return box;
}

/** The sphere about `centre` holding every xyz triple (three.js's computeBoundingSphere's). */
export function sphereAbout(centre: THREE.Vector3, xyz: ArrayLike<number>): THREE.Sphere {
  let r2 = 0;
  for (let i = 0; i + 2 < xyz.length; i += 3) {
    const dx = xyz[i] - centre.x, dy = xyz[i + 1] - centre.y, dz = xyz[i + 2] - centre.z;
    r2 = Math.max(r2, dx * dx + dy * dy + dz * dz);
  }
  return new THREE.Sphere(centre, Math.sqrt(r2));
}

function flat(v: number[][] | number[]): number[] {
  return Array.isArray(v[0]) ? (v as number[][]).flat() : (v as number[]);
}

function hullMesh(h: HullJson, colour: number, opacity: number): THREE.Mesh {
  const g = new THREE.BufferGeometry();
  g.setAttribute('position', new THREE.Float32BufferAttribute(flat(h.vertices), 3));
  g.setIndex(flat(h.triangles));
  g.computeVertexNormals();
  const m = new THREE.MeshLambertMaterial({ color: colour, transparent: true, opacity, side: THREE.DoubleSide, depthWrite: false });
  return new THREE.Mesh(g, m);
}

/** Whether a page's query (location.search) asks for render timing: perf=1. */
export function measureRequested(search: string): boolean {
  return new URLSearchParams(search).get('perf') === '1';
}

export class Scene3D {
  readonly renderer: THREE.WebGLRenderer;
  readonly camera: THREE.PerspectiveCamera;
  readonly controls: OrbitControls;
  private readonly scene = new THREE.Scene();
  private readonly labels: CSS2DRenderer;
  private readonly container: HTMLElement;
  private readonly landmarkGroup = new THREE.Group();
  private readonly fig8Group = new THREE.Group();
  private cloud: { points: THREE.Points; data: Cloud; lookup: VoxelLookup; rgb: Float32Array } | null = null;
  private mesh: THREE.Mesh | null = null;
  private cells: THREE.InstancedMesh | null = null;
  private preview: THREE.Points | null = null;
  private frame: { points: THREE.Points; capacity: number } | null = null;
  private frameStart: number | null = null;  // performance.now() at the frame's setFrame
  private framesDrawn = 0;
  private highlight: Set<number> | null = null;
  private cellsVisible = true;
  private pending = false;
  private readonly resizeObserver: ResizeObserver;
  private radiusUm = 1000;
  onCameraChange: (() => void) | null = null;
  frameSizeUm = 3;

  /** `measure`: time each simulation frame's drawing to the end (gl.finish) into data-render-ms. */
  constructor(
    container: HTMLElement,
    private readonly measure = false,
  ) {
    this.container = container;
    this.renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
    this.renderer.setPixelRatio(Math.min(2, window.devicePixelRatio || 1));
    this.renderer.setClearColor(0x101418);
    this.renderer.domElement.dataset.testid = 'view-canvas';
    container.appendChild(this.renderer.domElement);
    this.labels = new CSS2DRenderer();
    this.labels.domElement.className = 'view-labels';
    container.appendChild(this.labels.domElement);

    this.camera = new THREE.PerspectiveCamera(45, 1, 1, 1e6);
    this.camera.position.set(0, -3000, 1000);
    this.camera.up.set(0, 0, 1);  // LPS: +z is superior, so the specimen stands upright
    this.controls = new OrbitControls(this.camera, this.renderer.domElement);
    this.controls.enableDamping = false;
    this.controls.addEventListener('change', () => {
      this.requestRender();
      this.onCameraChange?.();
    });
    this.scene.add(new THREE.AmbientLight(0xffffff, 0.6));
    const sun = new THREE.DirectionalLight(0xffffff, 0.9);
    sun.position.set(1, -1, 2);
    this.camera.add(sun);
    this.scene.add(this.camera, this.landmarkGroup, this.fig8Group);
    this.resizeObserver = new ResizeObserver(() => this.resize());
    this.resizeObserver.observe(container);
    this.resize();
    this.precompileCloud();
  }

  // Sends the voxel cloud's shaders to the GPU now (three.js compiles without waiting for the
  // result; it reads the link status at the first draw): they compile while the page waits for
  // the state's cloud, instead of delaying its first picture (about 100 ms with SwiftShader).
  private precompileCloud(): void {
    const g = new THREE.BufferGeometry();
    g.setAttribute('position', new THREE.BufferAttribute(new Float32Array(3), 3));
    g.setAttribute('grey', new THREE.BufferAttribute(new Float32Array(1), 1));
    g.setAttribute('rgb', new THREE.BufferAttribute(new Float32Array(3), 3));
    const m = pointsMaterial(1, true);
    const points = new THREE.Points(g, m);
    this.scene.add(points);
    this.renderer.compile(this.scene, this.camera);
    this.scene.remove(points);
    g.dispose();  // the program stays cached while the cloud's material uses it
    m.dispose();
  }

  dispose(): void {
    this.resizeObserver.disconnect();
    this.controls.dispose();
    this.renderer.dispose();
    this.renderer.domElement.remove();
    this.labels.domElement.remove();
  }

  requestRender(): void {
    if (this.pending) return;
    this.pending = true;
    this.raf = requestAnimationFrame(() => {
      this.pending = false;
      this.renderNow();
    });
  }
  private raf = 0;

  renderNow(): void {
    if (this.pending) cancelAnimationFrame(this.raf);
    this.pending = false;
    this.renderer.render(this.scene, this.camera);
    this.labels.render(this.scene, this.camera);
    if (this.frameStart !== null) this.frameDrawn(this.frameStart);
  }

  // A simulation frame is on screen (drawn at most once per stream message). When measuring: its
  // upload and drawing time (gl.finish, so the time is the drawing's and not only its submission's).
  private frameDrawn(start: number): void {
    this.frameStart = null;
    if (this.measure) {
      this.renderer.getContext().finish();
      this.container.dataset.renderMs = (performance.now() - start).toFixed(2);
    }
    this.container.dataset.frames = String(++this.framesDrawn);
  }

  private resize(): void {
    const w = Math.max(1, this.container.clientWidth);
    const h = Math.max(1, this.container.clientHeight);
    // The observer's first call repeats the constructor's: a canvas given its size again would
    // still reallocate its buffers (about 100 ms with SwiftShader at 1280×800).
    const now = this.renderer.getSize(new THREE.Vector2());
    if (now.x === w && now.y === h && this.sized) return;
    this.sized = true;
    this.renderer.setSize(w, h);
    this.labels.setSize(w, h);
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
    const projScale = (h * this.renderer.getPixelRatio()) / (2 * Math.tan(THREE.MathUtils.degToRad(this.camera.fov) / 2));
    for (const p of [this.cloud?.points, this.preview, this.frame?.points])
      if (p) (p.material as THREE.ShaderMaterial).uniforms.projScale.value = projScale;
    this.projScale = projScale;
    this.requestRender();
  }
  private projScale = 400;
  private sized = false;

  private addPoints(geometry: THREE.BufferGeometry, sizeUm: number, threshold: boolean): THREE.Points {
    const material = pointsMaterial(sizeUm, threshold);
    material.uniforms.projScale.value = this.projScale;
    const points = new THREE.Points(geometry, material);
    points.frustumCulled = false;
    this.scene.add(points);
    return points;
  }

  private static drop(o: THREE.Object3D | null | undefined): void {
    if (!o) return;
    o.removeFromParent();
    o.traverse((c) => {
      const m = c as THREE.Mesh;
      m.geometry?.dispose();
      const mat = m.material as THREE.Material | THREE.Material[] | undefined;
      if (Array.isArray(mat)) mat.forEach((x) => x.dispose());
      else mat?.dispose();
    });
  }

  // ---- the voxel cloud -------------------------------------------------------------------------

  setCloud(data: Cloud | null): void {
    Scene3D.drop(this.cloud?.points);
    this.cloud = null;
    if (!data) return this.requestRender();
    const g = new THREE.BufferGeometry();
    g.setAttribute('position', new THREE.BufferAttribute(data.positions, 3));
    g.setAttribute('grey', new THREE.BufferAttribute(data.grey, 1));
    const rgb = new Float32Array(data.count * 3);
    g.setAttribute('rgb', new THREE.BufferAttribute(rgb, 3));
    // three.js's box and sphere (the box's centre, the farthest point's distance), found here in
    // two passes over the typed array instead of through a Vector3 per point (40 ms for 200 k).
    const box = boundsOf(data.positions);
    g.boundingBox = box;
    const sphere = box.isEmpty() ? new THREE.Sphere(new THREE.Vector3(), 1000) : sphereAbout(box.getCenter(new THREE.Vector3()), data.positions);
    g.boundingSphere = sphere;
    // Voxel pitch of the subsampled cloud: the volume of its bounding box shared among its points.
    const size = box.isEmpty() ? new THREE.Vector3() : box.getSize(new THREE.Vector3());
    const pitch = Math.cbrt(Math.max(1, size.x * size.y * size.z) / Math.max(1, data.count));
    // The box overestimates a rounded specimen's volume by about 2×: 0.7 of the pitch leaves gaps.
    const points = this.addPoints(g, Math.max(0.5, pitch * 0.7), true);
    this.cloud = { points, data, lookup: new VoxelLookup(data.voxels), rgb };
    this.radiusUm = sphere.radius;
    this.setCloudOpacity(this.cloudOpacity);
    this.recolourCloud();
  }

  /** Fits the camera to the cloud (a state opened without a restored camera). */
  fit(): void {
    const sphere = this.cloud?.points.geometry.boundingSphere ?? this.mesh?.geometry.boundingSphere;
    if (!sphere) return;
    const r = Math.max(sphere.radius, 1);
    this.controls.target.copy(sphere.center);
    this.camera.position.copy(sphere.center).add(new THREE.Vector3(0, -2.6 * r, 0.8 * r));
    this.camera.near = r / 100;
    this.camera.far = r * 100;
    this.camera.updateProjectionMatrix();
    this.controls.update();
    this.requestRender();
  }

  /** Opacity of the voxels (below 1 they stop hiding the cells and hulls inside them). */
  setCloudOpacity(opacity: number): void {
    this.cloudOpacity = opacity;
    if (!this.cloud) return;
    const m = this.cloud.points.material as THREE.ShaderMaterial;
    m.uniforms.opacity.value = opacity;
    m.transparent = opacity < 1;
    m.depthWrite = opacity >= 1;
    m.needsUpdate = true;
    this.requestRender();
  }
  private cloudOpacity = 1;

  setThreshold(grey: number): void {
    if (!this.cloud) return;
    (this.cloud.points.material as THREE.ShaderMaterial).uniforms.threshold.value = grey;
    this.requestRender();
  }

  setLayerVisible(layer: 'cloud' | 'mesh' | 'cells' | 'landmarks' | 'frame', visible: boolean): void {
    const o = { cloud: this.cloud?.points, mesh: this.mesh, cells: this.cells, landmarks: this.landmarkGroup, frame: this.frame?.points }[layer];
    if (layer === 'cells') this.cellsVisible = visible;
    if (o) o.visible = layer === 'cells' ? visible && !this.frame : visible;
    this.requestRender();
  }

  /** Highlights these voxels (indices into the state's cloud); null clears. Voxels that the
   *  subsampled cloud does not hold are not drawn. Returns how many are shown. */
  setHighlight(voxels: ArrayLike<number> | null): number {
    this.highlight = voxels ? new Set(Array.from(voxels)) : null;
    return this.recolourCloud();
  }

  private recolourCloud(): number {
    const c = this.cloud;
    if (!c) return 0;
    const { data, rgb } = c;
    for (let i = 0; i < data.count; ++i) greyColour(data.grey[i], data.greyMin, data.greyMax, rgb, 3 * i);
    let shown = 0;
    if (this.highlight) {
      for (const v of this.highlight) {
        const i = c.lookup.indexOf(v);
        if (i < 0) continue;
        rgb.set(kSelectionColour, 3 * i);
        ++shown;
      }
    }
    c.points.geometry.getAttribute('rgb').needsUpdate = true;
    this.requestRender();
    return shown;
  }

  // ---- mesh, landmarks, cells ------------------------------------------------------------------

  setMesh(data: Mesh | null): void {
    Scene3D.drop(this.mesh);
    this.mesh = null;
    if (!data) return this.requestRender();
    const g = new THREE.BufferGeometry();
    g.setAttribute('position', new THREE.BufferAttribute(data.positions, 3));
    g.setIndex(new THREE.BufferAttribute(data.indices, 1));
    g.computeVertexNormals();
    g.computeBoundingSphere();
    const m = new THREE.MeshLambertMaterial({ color: 0xd9b38c, transparent: true, opacity: 0.28, side: THREE.DoubleSide, depthWrite: false });
    this.mesh = new THREE.Mesh(g, m);
    this.mesh.renderOrder = 2;
    this.scene.add(this.mesh);
    this.requestRender();
  }

  setLandmarks(markers: LandmarkMarker[]): void {
    for (const c of [...this.landmarkGroup.children]) {
      c.traverse((o) => { if (o instanceof CSS2DObject) o.element.remove(); });
      Scene3D.drop(c);
    }
    const r = Math.max(2, this.radiusUm / 80);
    const geometry = new THREE.SphereGeometry(r, 16, 12);
    for (const l of markers) {
      if (!l.visible) continue;
      const m = new THREE.Mesh(geometry.clone(), new THREE.MeshLambertMaterial({ color: l.selected ? 0xffd400 : 0x33c3ff }));
      m.userData.landmarkId = l.id;
      m.position.set(...l.position);
      const label = document.createElement('div');
      label.className = 'landmark-label' + (l.selected ? ' selected' : '');
      label.textContent = l.label;
      label.dataset.testid = `landmark-label-${l.id}`;
      const tag = new CSS2DObject(label);
      tag.position.set(0, 0, r * 1.8);
      m.add(tag);
      this.landmarkGroup.add(m);
    }
    geometry.dispose();
    this.requestRender();
  }

  /** Stored cells as spheres of their radius, coloured by their type's index. */
  setCells(cells: { position_um: number[]; radius_um: number; typeIndex: number }[]): void {
    Scene3D.drop(this.cells);
    this.cells = null;
    if (cells.length) {
      const mesh = new THREE.InstancedMesh(new THREE.SphereGeometry(1, 12, 8), new THREE.MeshLambertMaterial(), cells.length);
      const m = new THREE.Matrix4();
      const colour = new THREE.Color();
      cells.forEach((c, i) => {
        const r = c.radius_um > 0 ? c.radius_um : 5;
        m.makeScale(r, r, r).setPosition(c.position_um[0], c.position_um[1], c.position_um[2]);
        mesh.setMatrixAt(i, m);
        mesh.setColorAt(i, colour.setRGB(...typeColour(c.typeIndex)));
      });
      this.cells = mesh;
      mesh.visible = this.cellsVisible && !this.frame;
      this.scene.add(mesh);
    }
    this.requestRender();
  }

  /** The cells a populate preview would place, as points in their type's colour; [] clears. */
  setPreviewCells(cells: { position_um: number[]; typeIndex: number }[], sizeUm: number): void {
    Scene3D.drop(this.preview);
    this.preview = null;
    if (cells.length) {
      const pos = new Float32Array(cells.length * 3);
      const rgb = new Float32Array(cells.length * 3);
      cells.forEach((c, i) => {
        pos.set(c.position_um.slice(0, 3), 3 * i);
        rgb.set(typeColour(c.typeIndex), 3 * i);
      });
      const g = new THREE.BufferGeometry();
      g.setAttribute('position', new THREE.BufferAttribute(pos, 3));
      g.setAttribute('rgb', new THREE.BufferAttribute(rgb, 3));
      this.preview = this.addPoints(g, sizeUm, false);
    }
    this.requestRender();
  }

  // ---- simulation frames -----------------------------------------------------------------------

  /** Draws a frame; reuses the buffers while they are large enough (latest frame wins, so one
   *  upload per displayed frame). */
  setFrame(frame: Frame | null, mode: ColourMode): void {
    if (!frame) {
      Scene3D.drop(this.frame?.points);
      this.frame = null;
      if (this.cells) this.cells.visible = this.cellsVisible;
      return this.requestRender();
    }
    this.frameStart = performance.now();
    // The simulated cells replace the stored ones on screen while frames come.
    if (this.cells) this.cells.visible = false;
    if (!this.frame || this.frame.capacity < frame.particles) {
      Scene3D.drop(this.frame?.points);
      const capacity = Math.max(1024, 2 ** Math.ceil(Math.log2(Math.max(1, frame.particles))));
      const g = new THREE.BufferGeometry();
      g.setAttribute('position', new THREE.BufferAttribute(new Float32Array(capacity * 3), 3).setUsage(THREE.DynamicDrawUsage));
      g.setAttribute('rgb', new THREE.BufferAttribute(new Float32Array(capacity * 3), 3).setUsage(THREE.DynamicDrawUsage));
      this.frame = { points: this.addPoints(g, this.frameSizeUm, false), capacity };
    }
    const { points } = this.frame;
    const g = points.geometry;
    const pos = g.getAttribute('position') as THREE.BufferAttribute;
    const rgb = g.getAttribute('rgb') as THREE.BufferAttribute;
    (pos.array as Float32Array).set(frame.positions);
    colourFrame(frame, mode, rgb.array as Float32Array);
    pos.clearUpdateRanges();
    pos.addUpdateRange(0, frame.particles * 3);
    rgb.clearUpdateRanges();
    rgb.addUpdateRange(0, frame.particles * 3);
    pos.needsUpdate = true;
    rgb.needsUpdate = true;
    g.setDrawRange(0, frame.particles);
    (points.material as THREE.ShaderMaterial).uniforms.sizeUm.value = this.frameSizeUm;
    this.requestRender();
  }

  // ---- Fig. 8 ----------------------------------------------------------------------------------

  setFig8(target: { hull: HullJson; target_hull: HullJson; segments: number[][][] } | null): void {
    for (const c of [...this.fig8Group.children]) Scene3D.drop(c);
    if (target) {
      this.fig8Group.add(hullMesh(target.target_hull, 0xe0402a, 0.35));
      this.fig8Group.add(hullMesh(target.hull, 0x9b6bd8, 0.45));
      const pts = target.segments.flatMap((s) => [...s[0], ...s[1]]);
      const g = new THREE.BufferGeometry();
      g.setAttribute('position', new THREE.Float32BufferAttribute(pts, 3));
      this.fig8Group.add(new THREE.LineSegments(g, new THREE.LineBasicMaterial({ color: 0x3ad05a })));
    }
    this.requestRender();
  }

  // ---- camera and picking ----------------------------------------------------------------------

  private casterAt(clientX: number, clientY: number): THREE.Raycaster {
    const rect = this.renderer.domElement.getBoundingClientRect();
    const ndc = new THREE.Vector2(((clientX - rect.left) / rect.width) * 2 - 1, -((clientY - rect.top) / rect.height) * 2 + 1);
    const caster = new THREE.Raycaster();
    caster.setFromCamera(ndc, this.camera);
    return caster;
  }

  /** The id of the landmark sphere under a client-space point, or null (to drag it). */
  landmarkAt(clientX: number, clientY: number): number | null {
    if (!this.landmarkGroup.visible) return null;
    const hits = this.casterAt(clientX, clientY).intersectObjects(this.landmarkGroup.children, false);
    return hits.length ? (hits[0].object.userData.landmarkId as number) : null;
  }

  /** Moves a landmark's sphere on screen (while it is dragged; the server has the last word). */
  previewLandmark(id: number, p: [number, number, number]): void {
    const m = this.landmarkGroup.children.find((c) => c.userData.landmarkId === id);
    if (!m) return;
    m.position.set(...p);
    this.requestRender();
  }

  /** The ray under a client-space point, in world µm (what POST /api/v1/pick takes). */
  rayAt(clientX: number, clientY: number): Ray {
    const caster = this.casterAt(clientX, clientY);
    const o = caster.ray.origin;
    const d = caster.ray.direction;
    return { origin_um: [o.x, o.y, o.z], direction: [d.x, d.y, d.z] };
  }

  viewDirection(): [number, number, number] {
    const d = new THREE.Vector3();
    this.camera.getWorldDirection(d);
    return [d.x, d.y, d.z];
  }

  /** The point under a client-space point on the plane through the orbit target facing the
   *  camera (a polygon pin: only its footprint across the view direction matters). */
  pointOnViewPlane(clientX: number, clientY: number): [number, number, number] {
    const ray = this.rayAt(clientX, clientY);
    const n = new THREE.Vector3(...this.viewDirection());
    const plane = new THREE.Plane().setFromNormalAndCoplanarPoint(n, this.controls.target);
    const hit = new THREE.Vector3();
    const r = new THREE.Ray(new THREE.Vector3(...ray.origin_um), new THREE.Vector3(...ray.direction));
    return r.intersectPlane(plane, hit) ? [hit.x, hit.y, hit.z] : [...ray.origin_um];
  }

  /** Client-space position of a landmark's sphere, or null when it is not drawn (tests). */
  landmarkScreen(id: number): { x: number; y: number } | null {
    const m = this.landmarkGroup.children.find((c) => c.userData.landmarkId === id);
    return m ? this.toScreen([m.position.x, m.position.y, m.position.z]) : null;
  }

  /** Client-space position of a world point (for the polygon overlay). */
  toScreen(p: [number, number, number]): { x: number; y: number } {
    const v = new THREE.Vector3(...p).project(this.camera);
    const rect = this.renderer.domElement.getBoundingClientRect();
    return { x: rect.left + ((v.x + 1) / 2) * rect.width, y: rect.top + ((1 - v.y) / 2) * rect.height };
  }

  pose(): CameraPose {
    const p = this.camera.position;
    const t = this.controls.target;
    return { position: [p.x, p.y, p.z], target: [t.x, t.y, t.z] };
  }

  setPose(pose: CameraPose): void {
    this.camera.position.set(...pose.position);
    this.controls.target.set(...pose.target);
    const r = Math.max(1, this.camera.position.distanceTo(this.controls.target));
    this.camera.near = r / 200;
    this.camera.far = r * 200;
    this.camera.updateProjectionMatrix();
    this.controls.update();
    this.requestRender();
  }
}
