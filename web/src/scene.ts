// The 3D view: built from the server's `hello` scene description (robot links with their
// visuals, the session's object, the table, the camera, the pads), moved from telemetry at
// display rate. World frame: z up, metres. Overlays each live in their own group so that a
// toggle only flips `visible`.

import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import { STLLoader } from 'three/addons/loaders/STLLoader.js';
import { OBJLoader } from 'three/addons/loaders/OBJLoader.js';
import { PLYLoader } from 'three/addons/loaders/PLYLoader.js';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
import { mergeVertices } from 'three/addons/utils/BufferGeometryUtils.js';
import type { Geometry, Hello, Pose, Quat, Scene, Telemetry, Vec3 } from './protocol';

export const overlayNames = [
  'contact points',
  'contact distances',
  'tactile pads',
  'estimate ghost',
  'virtual object',
  'camera',
  'forces',
] as const;
export type OverlayName = (typeof overlayNames)[number];

const BACKGROUND = 0x1d2127;

/// Camera presets (keys 0-3): where the camera sits relative to the focus point (between the
/// arm's base and the object), world frame, metres. `front` faces the robot from the far side of
/// the table (+x), `side` is the robot's right (-y), `top` looks down.
export const cameraPresets = {
  default: [0.6, -1.45, 0.5],
  front: [1.75, 0.0, 0.45],
  side: [0.0, -1.75, 0.3],
  top: [-0.05, 0.0, 1.9],
} as const;
export type CameraPreset = keyof typeof cameraPresets;

export const isUnsetPose = (p: Pose) => p.p[0] === 0 && p.p[1] === 0 && p.p[2] === 0 && p.q[0] === 1 && p.q[1] === 0 && p.q[2] === 0 && p.q[3] === 0;

function setPose(o: THREE.Object3D, pose: Pose): void {
  o.position.set(pose.p[0] ?? 0, pose.p[1] ?? 0, pose.p[2] ?? 0);
  o.quaternion.set(pose.q[1] ?? 0, pose.q[2] ?? 0, pose.q[3] ?? 0, pose.q[0] ?? 1);
}
const v3 = (a: ArrayLike<number | null>) => new THREE.Vector3(a[0] ?? 0, a[1] ?? 0, a[2] ?? 0);

function meshGeometry(vertices: Vec3[], triangles: [number, number, number][]): THREE.BufferGeometry {
  const g = new THREE.BufferGeometry();
  g.setAttribute('position', new THREE.Float32BufferAttribute(vertices.flat(), 3));
  g.setIndex(triangles.flat());
  g.computeVertexNormals();
  return g;
}

/// A three.js geometry of a scene shape; cylinders and capsules along z as in URDF and ODE.
export function shapeGeometry(s: Geometry): THREE.BufferGeometry {
  let g: THREE.BufferGeometry;
  switch (s.type) {
    case 'sphere':
      return new THREE.SphereGeometry(s.radius_m ?? 0.01, 32, 16);
    case 'box': {
      const h = s.half_extents_m ?? [0.01, 0.01, 0.01];
      return new THREE.BoxGeometry(2 * h[0], 2 * h[1], 2 * h[2]);
    }
    case 'cylinder':
      g = new THREE.CylinderGeometry(s.radius_m ?? 0.01, s.radius_m ?? 0.01, 2 * (s.half_length_m ?? 0.01), 32);
      g.rotateX(Math.PI / 2);
      return g;
    case 'capsule':
      g = new THREE.CapsuleGeometry(s.radius_m ?? 0.01, 2 * (s.half_length_m ?? 0.01), 8, 24);
      g.rotateX(Math.PI / 2);
      return g;
    case 'ellipsoid': {
      const r = s.radii_m ?? [0.01, 0.01, 0.01];
      g = new THREE.SphereGeometry(1, 32, 16);
      g.scale(r[0], r[1], r[2]);
      return g;
    }
    case 'mesh': {
      if (s.render_vertices_m?.length && s.render_triangles?.length) return meshGeometry(s.render_vertices_m, s.render_triangles);
      if (s.vertices_m?.length && s.triangles?.length) return meshGeometry(s.vertices_m, s.triangles);
      return new THREE.SphereGeometry(0.01);
    }
  }
}

/// Loads a mesh file by URL (the hello's mesh_url), typed by the file name's extension.
async function loadMeshFile(url: string, fileName: string): Promise<THREE.Object3D> {
  const ext = fileName.toLowerCase().split('.').pop();
  if (ext === 'stl') return new THREE.Mesh(await new STLLoader().loadAsync(url));
  if (ext === 'ply') {
    const g = await new PLYLoader().loadAsync(url);
    if (!g.hasAttribute('normal')) g.computeVertexNormals();
    return new THREE.Mesh(g);
  }
  if (ext === 'obj') return new OBJLoader().loadAsync(url);
  if (ext === 'gltf' || ext === 'glb') return (await new GLTFLoader().loadAsync(url)).scene;
  throw new Error(`${fileName}: no loader for .${ext}`);
}

function arrow(color: number): THREE.ArrowHelper {
  const a = new THREE.ArrowHelper(new THREE.Vector3(1, 0, 0), new THREE.Vector3(), 0.1, color, 0.02, 0.012);
  a.visible = false;
  return a;
}

/// A label in page pixels that follows a world point.
class Label {
  el: HTMLDivElement;
  world = new THREE.Vector3();
  shown = false;
  constructor(parent: HTMLElement, cls: string) {
    this.el = document.createElement('div');
    this.el.className = `label ${cls}`;
    this.el.style.display = 'none';
    parent.appendChild(this.el);
  }
  set(text: string, at: THREE.Vector3): void {
    this.el.textContent = text;
    this.world.copy(at);
    this.shown = true;
  }
  hide(): void {
    this.shown = false;
  }
}

/// The name of the GPU (or software rasteriser) WebGL runs on, from a throw-away context.
function probeGlRenderer(): string {
  try {
    const gl = document.createElement('canvas').getContext('webgl2') as WebGL2RenderingContext | null;
    if (!gl) return 'none';
    const ext = gl.getExtension('WEBGL_debug_renderer_info');
    const name = String(ext ? gl.getParameter(ext.UNMASKED_RENDERER_WEBGL) : gl.getParameter(gl.RENDERER));
    gl.getExtension('WEBGL_lose_context')?.loseContext();
    return name;
  } catch {
    return 'unknown';
  }
}

export interface PickResult {
  point: Vec3;
  object: string;
}

export class SceneView {
  readonly renderer: THREE.WebGLRenderer;
  readonly scene = new THREE.Scene();
  readonly camera: THREE.PerspectiveCamera;
  readonly controls: OrbitControls;
  readonly overlays = new Map<OverlayName, THREE.Group>();
  private linkGroups: THREE.Group[] = [];
  private linkIndex = new Map<string, number>();
  private objectGroup = new THREE.Group();
  private objectMesh: THREE.Mesh | null = null;
  private ghost = new THREE.Group();
  private virtualObject = new THREE.Group();
  private padMeshes: THREE.Mesh[] = [];
  private padNormals: THREE.ArrowHelper[] = [];
  private padPoints: THREE.Mesh[] = [];
  private distanceLines: THREE.LineSegments | null = null;
  private dragArrow = arrow(0xffd040);
  private dragSpring: THREE.Line;
  private disturbArrow = arrow(0xff4060);
  private impulseArrow = arrow(0xff8040);
  private impulseUntil_ms = 0;
  private labels: Label[] = [];
  private dragLabel: Label;
  private disturbLabel: Label;
  private impulseLabel: Label;
  private hello: Hello | null = null;
  private framed = false;
  private tableMesh: THREE.Mesh | null = null;
  private focus = new THREE.Vector3(0.35, 0, 0.8);
  /// Follow the hand: the camera and its target move with the palm.
  follow = false;
  private lastPalm: THREE.Vector3 | null = null;
  /// The preset last chosen (null after the user orbits).
  preset: CameraPreset | null = 'default';
  /// Grab point on the object (object frame) while a drag is shown, null otherwise.
  dragLocal: THREE.Vector3 | null = null;
  /// Force at which a pad shows full red (N).
  padForceScale_N = 10;

  /// The WebGL renderer's name (e.g. SwiftShader: software GL, as in headless chromium).
  readonly glRenderer: string;
  readonly softwareGl: boolean;

  constructor(private container: HTMLElement) {
    this.glRenderer = probeGlRenderer();
    // Software GL (SwiftShader, llvmpipe) draws every pixel on the CPU: no multisampling there,
    // and at most one pixel per CSS pixel.
    this.softwareGl = /swiftshader|llvmpipe|software/i.test(this.glRenderer);
    this.renderer = new THREE.WebGLRenderer({ antialias: !this.softwareGl, powerPreference: 'high-performance' });
    this.renderer.setPixelRatio(this.softwareGl ? 1 : Math.min(window.devicePixelRatio, 2));
    this.renderer.setClearColor(BACKGROUND);
    container.appendChild(this.renderer.domElement);
    this.renderer.domElement.id = 'view3d';
    this.camera = new THREE.PerspectiveCamera(45, 1, 0.01, 50);
    this.camera.up.set(0, 0, 1);
    // From the robot's right side, slightly above: the arm, the hand and the object side by side.
    this.camera.position.set(0.95, -1.45, 1.3);
    this.controls = new OrbitControls(this.camera, this.renderer.domElement);
    this.controls.target.set(0.35, 0, 0.8);
    this.controls.enableDamping = false;
    this.controls.update();
    this.controls.addEventListener('start', () => (this.preset = null));

    this.scene.add(new THREE.HemisphereLight(0xe8eeff, 0x4a4238, 2.2));
    const sun = new THREE.DirectionalLight(0xffffff, 1.4);
    sun.position.set(1, -2, 4);
    this.scene.add(sun);
    // A head light: what the user looks at is lit.
    const head = new THREE.DirectionalLight(0xffffff, 1.0);
    head.position.set(0, 0, 1);
    this.camera.add(head);
    this.scene.add(this.camera);
    const grid = new THREE.GridHelper(4, 40, 0x50565e, 0x363b42);
    grid.rotation.x = Math.PI / 2; // the grid in the z = 0 plane
    this.scene.add(grid);
    this.scene.add(new THREE.AxesHelper(0.2));

    for (const name of overlayNames) {
      const g = new THREE.Group();
      g.name = name;
      this.overlays.set(name, g);
      this.scene.add(g);
    }
    this.scene.add(this.objectGroup);
    this.overlays.get('estimate ghost')!.add(this.ghost);
    this.overlays.get('virtual object')!.add(this.virtualObject);
    const forces = this.overlays.get('forces')!;
    forces.add(this.dragArrow, this.disturbArrow, this.impulseArrow);
    this.dragSpring = new THREE.Line(
      new THREE.BufferGeometry().setFromPoints([new THREE.Vector3(), new THREE.Vector3()]),
      new THREE.LineDashedMaterial({ color: 0xffd040, dashSize: 0.01, gapSize: 0.006 }),
    );
    this.dragSpring.visible = false;
    forces.add(this.dragSpring);
    this.dragLabel = this.addLabel('force');
    this.disturbLabel = this.addLabel('force');
    this.impulseLabel = this.addLabel('force');
    this.resize();
    new ResizeObserver(() => this.resize()).observe(container);
  }

  private addLabel(cls: string): Label {
    const l = new Label(this.container, cls);
    this.labels.push(l);
    return l;
  }

  setOverlay(name: OverlayName, on: boolean): void {
    const g = this.overlays.get(name);
    if (g) g.visible = on;
    if (name === 'tactile pads') for (const m of this.padMeshes) m.visible = on;
  }

  /// Software GL draws every pixel on the CPU: when frames come slowly, draw the 3D view at a
  /// lower resolution (the browser scales it up), and back up when they are fast again.
  private pixelRatio = 1;
  private slowSince = -1;
  private fastSince = -1;
  adaptResolution(frameInterval_ms: number, now_ms: number): void {
    if (!this.softwareGl) return;
    const levels = [1, 0.75, 0.5];
    const i = levels.indexOf(this.pixelRatio);
    if (frameInterval_ms > 50) {
      this.fastSince = -1;
      if (this.slowSince < 0) this.slowSince = now_ms;
      if (now_ms - this.slowSince > 2000 && i < levels.length - 1) {
        this.setPixelRatio(levels[i + 1]);
        this.slowSince = -1;
      }
    } else if (frameInterval_ms < 22) {
      this.slowSince = -1;
      if (this.fastSince < 0) this.fastSince = now_ms;
      if (now_ms - this.fastSince > 5000 && i > 0) {
        this.setPixelRatio(levels[i - 1]);
        this.fastSince = -1;
      }
    }
  }
  private setPixelRatio(r: number): void {
    this.pixelRatio = r;
    this.renderer.setPixelRatio(r);
    this.resize();
  }
  get resolutionScale(): number {
    return this.pixelRatio;
  }

  private occludedRight_px = 0;
  /// Pixels at the right of the view that a panel covers: the projection centre moves to the
  /// middle of the rest (the orbit target is drawn where it can be seen).
  setOccludedRight(px: number): void {
    const w = Math.max(this.container.clientWidth, 1);
    this.occludedRight_px = Math.max(0, Math.min(px, w * 0.6));
    this.resize();
  }

  resize(): void {
    const w = Math.max(this.container.clientWidth, 1), h = Math.max(this.container.clientHeight, 1);
    this.renderer.setSize(w, h, false);
    this.renderer.domElement.style.width = `${w}px`;
    this.renderer.domElement.style.height = `${h}px`;
    const occ = Math.round(this.occludedRight_px);
    if (occ > 0) {
      // A sub-window of a wider image whose centre is `occ / 2` left of the canvas centre.
      this.camera.aspect = (w + occ) / h;
      this.camera.setViewOffset(w + occ, h, occ, 0, w, h);
    } else {
      this.camera.aspect = w / h;
      this.camera.clearViewOffset();
    }
    this.camera.updateProjectionMatrix();
  }

  /// Rebuilds everything from a hello (a new session or a reconnect).
  build(hello: Hello): void {
    this.hello = hello;
    const scene: Scene = hello.scene;
    for (const g of this.linkGroups) this.scene.remove(g);
    this.linkGroups = [];
    this.linkIndex.clear();
    this.padMeshes = [];
    this.padNormals = [];
    this.padPoints = [];
    for (const g of this.overlays.values()) if (g !== this.overlays.get('forces')) g.clear();
    this.overlays.get('estimate ghost')!.add(this.ghost);
    this.overlays.get('virtual object')!.add(this.virtualObject);
    this.objectGroup.clear();
    this.ghost.clear();
    this.virtualObject.clear();

    // Table (its top at height_m).
    const t = scene.table;
    const table = new THREE.Mesh(
      new THREE.BoxGeometry(2 * t.half_extents_m[0], 2 * t.half_extents_m[1], 2 * t.half_extents_m[2]),
      new THREE.MeshStandardMaterial({ color: 0x8b6f4e, roughness: 0.85 }),
    );
    table.position.set(t.centre_xy_m[0], t.centre_xy_m[1], t.height_m - t.half_extents_m[2]);
    table.name = 'table';
    this.tableMesh = table;
    const tableLegs = new THREE.Mesh(
      new THREE.BoxGeometry(2 * t.half_extents_m[0] * 0.9, 2 * t.half_extents_m[1] * 0.9, t.height_m - 2 * t.half_extents_m[2]),
      new THREE.MeshStandardMaterial({ color: 0x4a4038, roughness: 0.9, transparent: true, opacity: 0.35 }),
    );
    tableLegs.position.set(t.centre_xy_m[0], t.centre_xy_m[1], (t.height_m - 2 * t.half_extents_m[2]) / 2);
    this.objectGroup.add(table, tableLegs);

    // Robot links.
    const linkMaterial = new THREE.MeshStandardMaterial({ color: 0xb8c0c8, metalness: 0.35, roughness: 0.45 });
    const fingerMaterial = new THREE.MeshStandardMaterial({ color: 0x6f86a6, metalness: 0.25, roughness: 0.5 });
    const fingerLinks = new Set(scene.pads.map((p) => p.link));
    scene.robot.links.forEach((link, i) => {
      const g = new THREE.Group();
      g.name = link.name;
      this.linkIndex.set(link.name, i);
      for (const v of link.visuals) {
        const holder = new THREE.Group();
        setPose(holder, v.link_T_geometry);
        const material = fingerLinks.has(link.name) ? fingerMaterial : linkMaterial;
        const hasVertices = !!(v.geometry.vertices_m?.length || v.geometry.render_vertices_m?.length);
        if (v.mesh_url && !hasVertices) {
          const scale = v.mesh_scale ?? [1, 1, 1];
          holder.scale.set(scale[0], scale[1], scale[2]);
          loadMeshFile(v.mesh_url, v.mesh_file ?? v.mesh_url)
            .then((o) => {
              o.traverse((c) => {
                if ((c as THREE.Mesh).isMesh) (c as THREE.Mesh).material = material;
              });
              holder.add(o);
            })
            .catch((e: Error) => console.warn(`mesh ${v.mesh_url}: ${e.message}`));
        } else {
          holder.add(new THREE.Mesh(shapeGeometry(v.geometry), material));
        }
        g.add(holder);
      }
      this.linkGroups.push(g);
      this.scene.add(g);
    });

    // Pads: a disc on the link (tactile colouring), a point and its normal (contact points).
    const padPointMaterial = new THREE.MeshBasicMaterial({ color: 0x40e0ff });
    for (const pad of scene.pads) {
      const li = this.linkIndex.get(pad.link);
      if (li === undefined) continue;
      const normal = v3(pad.normal_link).normalize();
      const disc = new THREE.Mesh(
        new THREE.CylinderGeometry(pad.radius_m, pad.radius_m, 0.002, 20),
        new THREE.MeshStandardMaterial({ color: 0x607080, roughness: 0.6 }),
      );
      disc.quaternion.setFromUnitVectors(new THREE.Vector3(0, 1, 0), normal);
      disc.position.copy(v3(pad.position_link_m));
      disc.name = `pad ${pad.name}`;
      this.linkGroups[li].add(disc);
      this.padMeshes.push(disc);
      const point = new THREE.Mesh(new THREE.SphereGeometry(0.004, 10, 8), padPointMaterial);
      this.overlays.get('contact points')!.add(point);
      this.padPoints.push(point);
      const n = new THREE.ArrowHelper(normal, new THREE.Vector3(), 0.03, 0x40e0ff, 0.008, 0.005);
      this.overlays.get('contact points')!.add(n);
      this.padNormals.push(n);
    }
    const dl = new THREE.BufferGeometry();
    dl.setAttribute('position', new THREE.Float32BufferAttribute(new Float32Array(scene.pads.length * 6), 3));
    this.distanceLines = new THREE.LineSegments(dl, new THREE.LineBasicMaterial({ color: 0xfff070 }));
    this.distanceLines.frustumCulled = false;
    this.overlays.get('contact distances')!.add(this.distanceLines);

    // The session's object, its estimate (ghost) and the virtual object of the approach.
    const obj = scene.objects.find((o) => o.name === scene.object) ?? scene.objects[0];
    if (obj) {
      const geometry = shapeGeometry(obj.shape);
      const mesh = new THREE.Mesh(geometry, new THREE.MeshStandardMaterial({ color: obj.color, roughness: 0.55 }));
      mesh.name = obj.name;
      this.objectMesh = mesh;
      this.objectGroup.add(mesh);
      this.ghost.add(
        new THREE.Mesh(
          geometry,
          new THREE.MeshBasicMaterial({ color: 0x80ffb0, transparent: true, opacity: 0.28, depthWrite: false }),
        ),
        new THREE.LineSegments(new THREE.EdgesGeometry(mergeVertices(geometry.clone()), 25), new THREE.LineBasicMaterial({ color: 0x80ffb0 })),
      );
      this.virtualObject.add(
        new THREE.Mesh(geometry, new THREE.MeshBasicMaterial({ color: 0xc080ff, wireframe: true, transparent: true, opacity: 0.6 })),
      );
    }

    // The camera and its field of view (optical axis +z, x right, y down).
    const cam = scene.camera;
    const camGroup = new THREE.Group();
    setPose(camGroup, cam.world_T_camera);
    const depth = 0.2, half = Math.tan(((cam.fov_deg / 2) * Math.PI) / 180) * depth;
    const c = [
      [-half, -half, depth], [half, -half, depth], [half, half, depth], [-half, half, depth],
    ].map((p) => new THREE.Vector3(p[0], p[1], p[2]));
    const o = new THREE.Vector3();
    const pts = [o, c[0], o, c[1], o, c[2], o, c[3], c[0], c[1], c[1], c[2], c[2], c[3], c[3], c[0]];
    camGroup.add(new THREE.LineSegments(new THREE.BufferGeometry().setFromPoints(pts), new THREE.LineBasicMaterial({ color: 0x9ad0ff })));
    camGroup.add(new THREE.Mesh(new THREE.BoxGeometry(0.06, 0.04, 0.04), new THREE.MeshStandardMaterial({ color: 0x30363e })));
    const axis = new THREE.Line(
      new THREE.BufferGeometry().setFromPoints([o, new THREE.Vector3(0, 0, 2.0)]),
      new THREE.LineDashedMaterial({ color: 0x9ad0ff, dashSize: 0.03, gapSize: 0.03 }),
    );
    axis.computeLineDistances();
    camGroup.add(axis);
    this.overlays.get('camera')!.add(camGroup);
    this.framed = false;
  }

  /// Moves everything to one telemetry frame.
  update(t: Telemetry, now_ms: number): void {
    if (!this.hello) return;
    t.links.forEach((pose, i) => {
      const g = this.linkGroups[i];
      if (!g) return;
      // A link other than the root at exactly the identity pose has no pose in this frame (a
      // kinematic session sends the hand's links only): hidden rather than drawn at the origin.
      g.visible = i === 0 || !isUnsetPose(pose);
      setPose(g, pose);
    });
    if (this.objectMesh) setPose(this.objectMesh, t.object);
    setPose(this.ghost, t.object_estimate);
    setPose(this.virtualObject, t.grasp_target);
    this.virtualObject.visible = t.approach_active;
    if (!this.framed) {
      // Between the arm's base and the object.
      this.focus.set(0.6 * (t.object.p[0] ?? 0), 0.6 * (t.object.p[1] ?? 0), (t.object.p[2] ?? 0) + 0.05);
      if (this.preset) this.setCameraPreset(this.preset);
      else {
        // The user has moved the camera: keep where it is, look at the new focus.
        this.controls.target.copy(this.focus);
        this.controls.update();
      }
      this.framed = true;
    }
    const palm = v3(t.palm.p);
    if (this.follow && this.lastPalm) {
      const d = palm.clone().sub(this.lastPalm);
      this.camera.position.add(d);
      this.controls.target.add(d);
      this.controls.update();
    }
    this.lastPalm = palm;

    // Pads: world positions and normals from their links; colour by force.
    const pads = this.hello.scene.pads;
    const pos = this.distanceLines?.geometry.getAttribute('position') as THREE.BufferAttribute | undefined;
    for (let k = 0; k < pads.length; ++k) {
      const li = this.linkIndex.get(pads[k].link);
      const g = li === undefined ? undefined : this.linkGroups[li];
      if (!g) continue;
      g.updateMatrixWorld();
      const p = v3(pads[k].position_link_m).applyMatrix4(g.matrixWorld);
      const n = v3(pads[k].normal_link).normalize().transformDirection(g.matrixWorld);
      this.padPoints[k]?.position.copy(p);
      const arrowK = this.padNormals[k];
      if (arrowK) {
        arrowK.position.copy(p);
        arrowK.setDirection(n);
      }
      const l = t.contact_distance_m[k];
      if (pos) {
        const e = typeof l === 'number' && Number.isFinite(l) ? p.clone().addScaledVector(n, l) : p;
        pos.setXYZ(2 * k, p.x, p.y, p.z);
        pos.setXYZ(2 * k + 1, e.x, e.y, e.z);
      }
      const disc = this.padMeshes[k];
      if (disc) {
        const m = disc.material as THREE.MeshStandardMaterial;
        const f = t.pads.force_N[k] ?? 0;
        if (!t.pads.provided) m.color.setHex(0x607080);
        else {
          const s = Math.max(0, Math.min(1, (f ?? 0) / this.padForceScale_N));
          m.color.setRGB(0.2 + 0.8 * s, 0.35 * (1 - s) + 0.15, 0.9 * (1 - s) + 0.1);
          if (t.pads.touching[k]) m.emissive.setRGB(0.25 * s, 0.05, 0);
          else m.emissive.setRGB(0, 0, 0);
        }
      }
    }
    if (pos) pos.needsUpdate = true;

    // Drag spring and force.
    const drag = t.drag;
    if (drag.active && this.dragLocal && this.objectMesh) {
      this.objectMesh.updateMatrixWorld();
      const grab = this.dragLocal.clone().applyMatrix4(this.objectMesh.matrixWorld);
      const target = v3(drag.target_world_m);
      const sp = this.dragSpring.geometry.getAttribute('position') as THREE.BufferAttribute;
      sp.setXYZ(0, grab.x, grab.y, grab.z);
      sp.setXYZ(1, target.x, target.y, target.z);
      sp.needsUpdate = true;
      this.dragSpring.computeLineDistances();
      this.dragSpring.visible = true;
      this.showForce(this.dragArrow, this.dragLabel, grab, v3(drag.force_N), 'drag');
    } else if (drag.active && this.objectMesh) {
      this.dragSpring.visible = false;
      this.showForce(this.dragArrow, this.dragLabel, this.objectMesh.position, v3(drag.force_N), 'drag');
    } else {
      this.dragSpring.visible = false;
      this.dragArrow.visible = false;
      this.dragLabel.hide();
    }
    const fd = v3(t.disturbance.force_N);
    if (fd.length() > 1e-6 && this.objectMesh) this.showForce(this.disturbArrow, this.disturbLabel, this.objectMesh.position, fd, 'force');
    else {
      this.disturbArrow.visible = false;
      this.disturbLabel.hide();
    }
    if (now_ms > this.impulseUntil_ms) {
      this.impulseArrow.visible = false;
      this.impulseLabel.hide();
    }
  }

  /// Shows an impulse arrow (N s) at a point for a second (impulses last one tick).
  showImpulse(vector: Vec3, point: Vec3, now_ms: number): void {
    const v = v3(vector);
    const len = v.length();
    if (!(len > 0)) return;
    const dir = v.clone().normalize();
    const shaft = Math.min(0.25, 0.05 + 0.1 * len);
    // The arrow ends at the point where the impulse acts.
    this.impulseArrow.position.copy(v3(point).addScaledVector(dir, -shaft));
    this.impulseArrow.setDirection(dir);
    this.impulseArrow.setLength(shaft, 0.025, 0.014);
    this.impulseArrow.visible = true;
    this.impulseLabel.set(`impulse ${len.toFixed(2)} N s`, v3(point).addScaledVector(dir, -shaft));
    this.impulseUntil_ms = now_ms + 1200;
  }

  private showForce(a: THREE.ArrowHelper, label: Label, at: THREE.Vector3, f: THREE.Vector3, what: string): void {
    const mag = f.length();
    if (!(mag > 1e-6)) {
      a.visible = false;
      label.hide();
      return;
    }
    const len = Math.min(0.3, 0.02 + 0.01 * mag);
    a.position.copy(at);
    a.setDirection(f.clone().normalize());
    a.setLength(len, Math.min(0.025, len * 0.4), 0.012);
    a.visible = true;
    label.set(`${what} ${mag.toFixed(2)} N`, at.clone().addScaledVector(f.clone().normalize(), len));
  }

  render(): void {
    this.renderer.render(this.scene, this.camera);
    const forces = this.overlays.get('forces')!.visible;
    for (const l of this.labels) {
      const p = forces && l.shown ? this.toPage(l.world, false) : null;
      if (!p) l.el.style.display = 'none';
      else {
        l.el.style.display = 'block';
        l.el.style.transform = `translate(${p.x.toFixed(0)}px, ${p.y.toFixed(0)}px)`;
      }
    }
  }

  /// A world point in pixels: of the page (absolute) or of the view's container.
  toPage(world: THREE.Vector3, page = true): { x: number; y: number } | null {
    const ndc = world.clone().project(this.camera);
    if (ndc.z < -1 || ndc.z > 1) return null;
    const rect = this.renderer.domElement.getBoundingClientRect();
    const x = ((ndc.x + 1) / 2) * rect.width, y = ((1 - ndc.y) / 2) * rect.height;
    return page ? { x: rect.left + x, y: rect.top + y } : { x, y };
  }

  /// Puts the camera at a preset around the focus point (between the arm's base and the object).
  setCameraPreset(p: CameraPreset): void {
    const o = cameraPresets[p];
    this.controls.target.copy(this.focus);
    this.camera.position.set(this.focus.x + o[0], this.focus.y + o[1], this.focus.z + o[2]);
    this.controls.update();
    this.preset = p;
  }

  /// The scene part a name stands for: 'object' (the session's object) or its name, 'table',
  /// 'hand' (the palm link) or any robot link by name.
  private partOf(name: string): THREE.Object3D | null {
    if (this.objectMesh && (name === 'object' || name === this.objectMesh.name)) return this.objectMesh;
    if (name === 'table') return this.tableMesh;
    const link = name === 'hand' ? this.hello?.scene.robot.palm_link : name;
    const li = link === undefined ? undefined : this.linkIndex.get(link);
    return li === undefined ? null : this.linkGroups[li];
  }

  /// The page pixel position of a part (see partOf): its visual centre (a link frame often sits
  /// at its joint); for the table, the centre of its top.
  screenPositionOf(name: string): { x: number; y: number } | null {
    const part = this.partOf(name);
    if (!part) return null;
    const box = new THREE.Box3().setFromObject(part);
    const world = box.isEmpty() ? part.getWorldPosition(new THREE.Vector3()) : box.getCenter(new THREE.Vector3());
    if (part === this.tableMesh) world.z = box.max.z;
    return this.toPage(world);
  }

  /// The page pixel rectangle that a part's bounding box (its 8 corners) projects to, or null.
  screenBoxOf(name: string): { left: number; top: number; right: number; bottom: number } | null {
    const part = this.partOf(name);
    if (!part) return null;
    const box = new THREE.Box3().setFromObject(part);
    if (box.isEmpty()) return null;
    let out: { left: number; top: number; right: number; bottom: number } | null = null;
    for (let i = 0; i < 8; ++i) {
      const c = new THREE.Vector3(i & 1 ? box.max.x : box.min.x, i & 2 ? box.max.y : box.min.y, i & 4 ? box.max.z : box.min.z);
      const p = this.toPage(c);
      if (!p) return null;
      out = out
        ? { left: Math.min(out.left, p.x), top: Math.min(out.top, p.y), right: Math.max(out.right, p.x), bottom: Math.max(out.bottom, p.y) }
        : { left: p.x, top: p.y, right: p.x, bottom: p.y };
    }
    return out;
  }

  /// The object under a page point: the hit point (world) or null.
  pick(pageX: number, pageY: number): PickResult | null {
    if (!this.objectMesh) return null;
    const ray = this.rayAt(pageX, pageY);
    const hit = ray.intersectObject(this.objectMesh, false)[0];
    return hit ? { point: [hit.point.x, hit.point.y, hit.point.z], object: this.objectMesh.name } : null;
  }

  rayAt(pageX: number, pageY: number): THREE.Raycaster {
    const rect = this.renderer.domElement.getBoundingClientRect();
    const ndc = new THREE.Vector2(((pageX - rect.left) / rect.width) * 2 - 1, -((pageY - rect.top) / rect.height) * 2 + 1);
    const r = new THREE.Raycaster();
    r.setFromCamera(ndc, this.camera);
    return r;
  }

  /// Where the ray through a page point meets the plane through `through` facing the camera.
  pointOnViewPlane(pageX: number, pageY: number, through: THREE.Vector3): THREE.Vector3 | null {
    const normal = this.camera.getWorldDirection(new THREE.Vector3());
    const plane = new THREE.Plane().setFromNormalAndCoplanarPoint(normal, through);
    return this.rayAt(pageX, pageY).ray.intersectPlane(plane, new THREE.Vector3());
  }

  /// Remembers the grab point in the object's frame, so the spring is drawn from where it was grabbed.
  setDragGrab(worldPoint: Vec3 | null): void {
    if (!worldPoint || !this.objectMesh) {
      this.dragLocal = null;
      return;
    }
    this.objectMesh.updateMatrixWorld();
    this.dragLocal = v3(worldPoint).applyMatrix4(this.objectMesh.matrixWorld.clone().invert());
  }

  get objectName(): string | null {
    return this.objectMesh?.name ?? null;
  }

  /// The object's drawn pose (world): position (m) and quaternion (w, x, y, z).
  objectPose(): { p: Vec3; q: Quat } | null {
    const m = this.objectMesh;
    if (!m) return null;
    return { p: [m.position.x, m.position.y, m.position.z], q: [m.quaternion.w, m.quaternion.x, m.quaternion.y, m.quaternion.z] };
  }

  get objectPosition(): THREE.Vector3 | null {
    return this.objectMesh ? this.objectMesh.position.clone() : null;
  }
}
