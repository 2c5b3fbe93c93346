// The 3D view: trajectories, keyframes, landmarks, loop edges, current pose, ground truth and the
// map (Gaussian splats through @mkkellogg/gaussian-splats-3d, or their centres as points).
// World frame of dkvins: z up (the camera's up is +z).
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';

const COLORS = { odometry: 0x33aaff, loop: 0xffaa22, gt: 0x888888, keyframe: 0xffffff, landmark: 0x66ff66, edge: 0xff3366 };

// A line whose points grow; capacity doubles as needed.
class GrowingLine {
  constructor(scene, color, vertexColors = false) {
    this.n = 0;
    this.cap = 1024;
    this.geometry = new THREE.BufferGeometry();
    this.positions = new Float32Array(this.cap * 3);
    this.geometry.setAttribute('position', new THREE.BufferAttribute(this.positions, 3));
    if (vertexColors) {
      this.colors = new Float32Array(this.cap * 3);
      this.geometry.setAttribute('color', new THREE.BufferAttribute(this.colors, 3));
    }
    const material = new THREE.LineBasicMaterial(vertexColors ? { vertexColors: true } : { color });
    this.line = new THREE.Line(this.geometry, material);
    this.line.frustumCulled = false;
    scene.add(this.line);
  }
  grow(cap) {
    const p = new Float32Array(cap * 3); p.set(this.positions); this.positions = p;
    this.geometry.setAttribute('position', new THREE.BufferAttribute(p, 3));
    if (this.colors) {
      const c = new Float32Array(cap * 3); c.set(this.colors); this.colors = c;
      this.geometry.setAttribute('color', new THREE.BufferAttribute(c, 3));
    }
    this.cap = cap;
  }
  set(points) { this.n = 0; this.append(points); }
  append(points) {  // points: [[t, x, y, z], ...]
    if (this.n + points.length > this.cap) this.grow(Math.max(this.cap * 2, this.n + points.length));
    for (const p of points) { this.positions.set([p[1], p[2], p[3]], this.n * 3); this.n++; }
    this.geometry.attributes.position.needsUpdate = true;
    this.geometry.setDrawRange(0, this.n);
  }
  setColors(rgb) {  // rgb: [[r, g, b], ...] per point
    for (let i = 0; i < Math.min(rgb.length, this.n); i++) this.colors.set(rgb[i], i * 3);
    this.geometry.attributes.color.needsUpdate = true;
  }
  showFirst(k) { this.geometry.setDrawRange(0, Math.min(k, this.n)); }
}

function makePoints(scene, color, size) {
  const geometry = new THREE.BufferGeometry();
  geometry.setAttribute('position', new THREE.BufferAttribute(new Float32Array(0), 3));
  const points = new THREE.Points(geometry, new THREE.PointsMaterial({ color, size, sizeAttenuation: false }));
  points.frustumCulled = false;
  scene.add(points);
  return points;
}

function setPoints(points, xyz) {  // xyz: [[x, y, z], ...] or [[t, x, y, z], ...]
  const a = new Float32Array(xyz.length * 3);
  xyz.forEach((p, i) => a.set(p.length === 4 ? [p[1], p[2], p[3]] : p, i * 3));
  points.geometry.setAttribute('position', new THREE.BufferAttribute(a, 3));
}

export class Scene3D {
  constructor(canvas) {
    this.renderer = new THREE.WebGLRenderer({ canvas, antialias: true, preserveDrawingBuffer: true });
    this.renderer.setClearColor(0x202020);
    this.scene = new THREE.Scene();
    this.camera = new THREE.PerspectiveCamera(60, 1, 0.01, 1000);
    this.camera.up.set(0, 0, 1);
    this.camera.position.set(-4, -6, 5);
    this.controls = new OrbitControls(this.camera, canvas);
    this.scene.add(new THREE.GridHelper(20, 20, 0x444444, 0x333333).rotateX(Math.PI / 2));
    this.scene.add(new THREE.AxesHelper(0.5));
    this.odometry = new GrowingLine(this.scene, COLORS.odometry, true);
    this.loop = new GrowingLine(this.scene, COLORS.loop);
    this.gt = new GrowingLine(this.scene, COLORS.gt);
    this.keyframes = makePoints(this.scene, COLORS.keyframe, 5);
    this.landmarks = makePoints(this.scene, COLORS.landmark, 2);
    this.edges = new THREE.LineSegments(new THREE.BufferGeometry(), new THREE.LineBasicMaterial({ color: COLORS.edge }));
    this.scene.add(this.edges);
    this.pose = new THREE.AxesHelper(0.4);
    this.scene.add(this.pose);
    this.follow = false;
    this.fitted = false;
    this.odometryColored = false;
    const resize = () => {
      const w = canvas.clientWidth, h = canvas.clientHeight;
      this.renderer.setSize(w, h, false);
      this.camera.aspect = w / Math.max(h, 1);
      this.camera.updateProjectionMatrix();
    };
    window.addEventListener('resize', resize);
    resize();
    const loop = () => { this.render(); requestAnimationFrame(loop); };
    requestAnimationFrame(loop);
  }
  render() {
    if (this.follow) this.controls.target.copy(this.pose.position);
    this.controls.update();
    this.renderer.render(this.scene, this.camera);
  }
  // Odometry points appended (live); the line is blue until error colours are set.
  appendOdometry(points) {
    const from = this.odometry.n;
    this.odometry.append(points);
    for (let i = from; i < this.odometry.n; i++) this.odometry.colors.set([0.2, 0.67, 1.0], 3 * i);
    this.odometry.geometry.attributes.color.needsUpdate = true;
    if (!this.fitted && this.odometry.n >= 2) this.fitTo(this.odometry.positions, this.odometry.n);
    return from;
  }
  setPose(p) {  // [x, y, z, qw, qx, qy, qz]
    this.pose.position.set(p[0], p[1], p[2]);
    this.pose.quaternion.set(p[4], p[5], p[6], p[3]);
  }
  setPosePosition(x, y, z) { this.pose.position.set(x, y, z); }
  setKeyframes(points) { setPoints(this.keyframes, points); }
  setLandmarks(points) { setPoints(this.landmarks, points); }
  setLoopCorrected(points) { this.loop.set(points); }
  setGroundTruth(points) { this.gt.set(points); }
  // Loop edges between keyframes, found by time among `keyframes` ([[t, x, y, z], ...]).
  setLoops(loops, keyframes) {
    const near = (t) => keyframes.reduce((b, k) => (Math.abs(k[0] - t) < Math.abs(b[0] - t) ? k : b), keyframes[0]);
    const a = [];
    if (keyframes.length) for (const l of loops) { const q = near(l[0]), c = near(l[1]); a.push(q[1], q[2], q[3], c[1], c[2], c[3]); }
    this.edges.geometry.setAttribute('position', new THREE.BufferAttribute(new Float32Array(a), 3));
  }
  colorOdometry(rgb) { this.odometry.setColors(rgb); }
  showOdometryUpTo(k) { this.odometry.showFirst(k); }
  fitTo(positions, n) {
    const box = new THREE.Box3();
    for (let i = 0; i < n; i++) box.expandByPoint(new THREE.Vector3(positions[3 * i], positions[3 * i + 1], positions[3 * i + 2]));
    const c = box.getCenter(new THREE.Vector3()), size = Math.max(box.getSize(new THREE.Vector3()).length(), 1);
    this.controls.target.copy(c);
    this.camera.position.set(c.x - 0.6 * size, c.y - 0.9 * size, c.z + 0.8 * size);
    this.fitted = size > 1.5 || n > 200;
  }
  // The map: splats through the npm renderer, or their centres as coloured points if it fails.
  async loadMap(url) {
    try {
      const GS = await import('/vendor/gaussian-splats-3d.module.js');
      const viewer = new GS.DropInViewer({ sharedMemoryForWorkers: false, gpuAcceleratedSort: false });
      await viewer.addSplatScene(url, { format: GS.SceneFormat.Ply, showLoadingUI: false });
      this.scene.add(viewer);
      this.splatCount = viewer.splatMesh ? viewer.splatMesh.getSplatCount() : 0;
      return 'splats (gaussian-splats-3d)';
    } catch (e) {
      const buf = await (await fetch(url)).arrayBuffer();
      const { xyz, rgb } = parsePlyCentres(buf);
      const g = new THREE.BufferGeometry();
      g.setAttribute('position', new THREE.BufferAttribute(xyz, 3));
      g.setAttribute('color', new THREE.BufferAttribute(rgb, 3));
      this.scene.add(new THREE.Points(g, new THREE.PointsMaterial({ size: 2, sizeAttenuation: false, vertexColors: true })));
      this.splatCount = xyz.length / 3;
      return 'splat centres as points (' + (e && e.message ? e.message : e) + ')';
    }
  }
}

// Centres and colours (f_dc_*, the SH band 0, or red/green/blue) of a binary little-endian PLY.
export function parsePlyCentres(buf) {
  const bytes = new Uint8Array(buf);
  const headerEnd = new TextDecoder().decode(bytes.subarray(0, Math.min(bytes.length, 65536))).indexOf('end_header\n');
  if (headerEnd < 0) throw new Error('map.ply: no end_header');
  const header = new TextDecoder().decode(bytes.subarray(0, headerEnd)).split('\n');
  let count = 0; const props = []; let offset = 0;
  const sizes = { float: 4, float32: 4, double: 8, uchar: 1, uint8: 1, int: 4, uint: 4, short: 2, ushort: 2 };
  for (const line of header) {
    const w = line.trim().split(/\s+/);
    if (w[0] === 'element' && w[1] === 'vertex') count = parseInt(w[2]);
    if (w[0] === 'property') { props.push({ name: w[2], type: w[1], offset }); offset += sizes[w[1]] || 4; }
  }
  const stride = offset, view = new DataView(buf, headerEnd + 'end_header\n'.length);
  const get = (i, p) => (p.type.startsWith('float') ? view.getFloat32(i * stride + p.offset, true) : view.getUint8(i * stride + p.offset) / 255);
  const by = Object.fromEntries(props.map(p => [p.name, p]));
  const xyz = new Float32Array(count * 3), rgb = new Float32Array(count * 3);
  const SH0 = 0.28209479177387814;
  for (let i = 0; i < count; i++) {
    xyz.set([get(i, by.x), get(i, by.y), get(i, by.z)], 3 * i);
    if (by.f_dc_0) rgb.set([0, 1, 2].map(k => Math.min(1, Math.max(0, 0.5 + SH0 * get(i, by['f_dc_' + k])))), 3 * i);
    else if (by.red) rgb.set([get(i, by.red), get(i, by.green), get(i, by.blue)], 3 * i);
    else rgb.set([0.8, 0.8, 0.8], 3 * i);
  }
  return { xyz, rgb };
}
