// SPDX-License-Identifier: BSD-3-Clause
// coopkin's viewer: replays a recording (both arms as links between joint frames, joint axes, tool frames, held
// parts, the grasp), or, in pose mode, shows a chain with one slider per joint. docs/viewer.md describes it.
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import { CSS2DRenderer, CSS2DObject } from 'three/addons/renderers/CSS2DRenderer.js';
import { parseRecording, frameAt, RecordingError } from './recording.js';

const BACKGROUND = 0xf4f5f7;
const ARM_COLORS = [0x2f6db5, 0xc0562f];  // master blue, slave orange
const $ = (id) => document.getElementById(id);

// ---- kinematics (the chain convention of chain.hpp: T_i = T_{i-1} * origin_i * motion_i(q_i)) ----

function poseMatrix(p) {
  const m = new THREE.Matrix4();
  const R = p.R;
  m.set(R[0], R[1], R[2], p.p[0], R[3], R[4], R[5], p.p[1], R[6], R[7], R[8], p.p[2], 0, 0, 0, 1);
  return m;
}

/// World frames of an arm at joint values q (from frame offset): base, each joint frame, tool.
function armFrames(arm, q) {
  const frames = [];
  const T = arm.baseM.clone();
  frames.push(T.clone());
  const motion = new THREE.Matrix4();
  for (let i = 0; i < arm.n; ++i) {
    const j = arm.joints[i];
    T.multiply(j.originM);
    if (j.type === 'revolute') motion.makeRotationAxis(j.axisV, q[i]);
    else motion.makeTranslation(j.axisV.x * q[i], j.axisV.y * q[i], j.axisV.z * q[i]);
    T.multiply(motion);
    frames.push(T.clone());
  }
  T.multiply(arm.toolM);
  frames.push(T);
  return frames;
}

/// Limit margin in [0, 1]: 1 at mid-range (or no limits), 0 at a limit.
function margin(j, q) {
  if (!Number.isFinite(j.lower) || !Number.isFinite(j.upper) || !(j.upper > j.lower)) return 1;
  return Math.max(0, Math.min(1, (2 * Math.min(q - j.lower, j.upper - q)) / (j.upper - j.lower)));
}

function marginColor(m, flagged, out) {
  if (flagged) return out.setRGB(0.9, 0.05, 0.6);  // beyond a limit: magenta
  // red (at the limit) -> amber -> green (>= 40 % of the half range left)
  const t = Math.min(1, m / 0.4);
  return out.setHSL((t * 120) / 360, 0.75, 0.45);
}

// ---- scene objects ----

function cylinderBetween(a, b, radius, material) {
  const d = new THREE.Vector3().subVectors(b, a);
  const len = d.length();
  const mesh = new THREE.Mesh(new THREE.CylinderGeometry(radius, radius, 1, 16), material);
  mesh.userData.update = (p, q) => {
    const dd = new THREE.Vector3().subVectors(q, p);
    const l = dd.length();
    mesh.visible = l > 1e-9;
    if (!mesh.visible) return;
    mesh.position.copy(p).addScaledVector(dd, 0.5);
    mesh.scale.set(1, l, 1);
    mesh.quaternion.setFromUnitVectors(new THREE.Vector3(0, 1, 0), dd.divideScalar(l));
  };
  if (len > 0) mesh.userData.update(a, b);
  return mesh;
}

function triad(size, radius, opacity = 1) {
  const g = new THREE.Group();
  const colors = [0xd0302a, 0x2a9a3a, 0x2a52d0];
  const dirs = [new THREE.Vector3(1, 0, 0), new THREE.Vector3(0, 1, 0), new THREE.Vector3(0, 0, 1)];
  for (let k = 0; k < 3; ++k) {
    const m = new THREE.MeshBasicMaterial({ color: colors[k], transparent: opacity < 1, opacity });
    const c = new THREE.Mesh(new THREE.CylinderGeometry(radius, radius, size, 8), m);
    c.quaternion.setFromUnitVectors(new THREE.Vector3(0, 1, 0), dirs[k]);
    c.position.copy(dirs[k]).multiplyScalar(size / 2);
    g.add(c);
  }
  return g;
}

function label(text) {
  const div = document.createElement('div');
  div.className = 'label';
  div.textContent = text;
  return new CSS2DObject(div);
}

function setFromMatrix(obj, m) {
  m.decompose(obj.position, obj.quaternion, obj.scale);
}

class ArmView {
  constructor(arm, color, scale, scene) {
    this.arm = arm;
    this.r = scale;
    this.group = new THREE.Group();
    scene.add(this.group);
    const linkMat = new THREE.MeshStandardMaterial({ color, roughness: 0.6, metalness: 0.1 });
    this.links = [];
    for (let i = 0; i <= arm.n; ++i) {
      const link = cylinderBetween(new THREE.Vector3(), new THREE.Vector3(), 0.45 * scale, linkMat);
      this.links.push(link);
      this.group.add(link);
    }
    this.joints = [];
    this.axes = [];
    for (let i = 0; i < arm.n; ++i) {
      const mat = new THREE.MeshStandardMaterial({ color: 0x40a040, roughness: 0.5 });
      const s = new THREE.Mesh(new THREE.SphereGeometry(scale, 24, 16), mat);
      this.joints.push(s);
      this.group.add(s);
      const axisMat = new THREE.MeshStandardMaterial({ color: 0x222222, roughness: 0.7 });
      const a = new THREE.Mesh(
        arm.joints[i].type === 'revolute'
          ? new THREE.CylinderGeometry(0.35 * scale, 0.35 * scale, 3.2 * scale, 12)
          : new THREE.BoxGeometry(0.5 * scale, 3.2 * scale, 0.5 * scale),
        axisMat,
      );
      this.axes.push(a);
      this.group.add(a);
      const l = label(arm.joints[i].label || arm.joints[i].name);
      l.center.set(-0.15, 1.1);  // above and right of the joint
      s.add(l);
    }
    this.baseTriad = triad(4 * scale, 0.15 * scale);
    this.baseTriad.add(label(arm.base_label || arm.name + ' base'));
    this.toolTriad = triad(3 * scale, 0.15 * scale);
    this.toolTriad.add(label(arm.tool_label || arm.name + ' tool'));
    this.group.add(this.baseTriad, this.toolTriad);
    this.color = new THREE.Color();
  }

  /// Place the arm at joint values q with limit flags (null: none); returns its world frames.
  update(q, flags) {
    const F = armFrames(this.arm, q);
    const pts = F.map((m) => new THREE.Vector3().setFromMatrixPosition(m));
    for (let i = 0; i <= this.arm.n; ++i) this.links[i].userData.update(pts[i], pts[i + 1]);
    const up = new THREE.Vector3(0, 1, 0);
    for (let i = 0; i < this.arm.n; ++i) {
      const j = this.arm.joints[i];
      const s = this.joints[i];
      s.position.copy(pts[i + 1]);
      marginColor(margin(j, q[i]), flags ? flags[i] !== 0 : false, s.material.color);
      const rot = new THREE.Matrix3().setFromMatrix4(F[i + 1]);
      const w = j.axisV.clone().applyMatrix3(rot).normalize();
      const a = this.axes[i];
      a.position.copy(pts[i + 1]);
      a.quaternion.setFromUnitVectors(up, w);
    }
    setFromMatrix(this.baseTriad, F[0]);
    setFromMatrix(this.toolTriad, F[this.arm.n + 1]);
    this.frames = F;
    return F;
  }
}

function partMesh(part) {
  const [a, b, c] = part.size;
  let geo;
  if (part.shape === 'box') geo = new THREE.BoxGeometry(a, b, c);
  else {
    const radius = part.shape === 'hexagon' ? a / Math.sqrt(3) : a;
    geo = new THREE.CylinderGeometry(radius, radius, b, part.shape === 'hexagon' ? 6 : 32);
    geo.rotateX(Math.PI / 2);  // the part's axis along its z
  }
  const mesh = new THREE.Mesh(geo, new THREE.MeshStandardMaterial({ color: part.color || '#c8a040', metalness: 0.3, roughness: 0.4 }));
  const g = new THREE.Group();
  g.add(mesh);
  g.userData.inTool = poseMatrix(part.in_tool);
  return g;
}

// ---- traces ----

class Trace {
  constructor(parent, title, series, unit, t, onSeek, log = false, signal = undefined) {
    const h = document.createElement('h2');
    h.textContent = title;
    parent.appendChild(h);
    const legend = document.createElement('div');
    legend.className = 'legend';
    for (const s of series) {
      const sp = document.createElement('span');
      sp.innerHTML = `<i style="background:${s.color}"></i>`;
      sp.appendChild(document.createTextNode(s.name));
      legend.appendChild(sp);
    }
    parent.appendChild(legend);
    this.canvas = document.createElement('canvas');
    this.canvas.className = 'trace';
    parent.appendChild(this.canvas);
    this.series = series;
    this.unit = unit;
    this.t = t;
    let max = 0;
    for (const s of series) for (const v of s.y) if (Number.isFinite(v)) max = Math.max(max, v);
    this.log = log;
    this.max = max > 0 ? max * 1.05 : 1;
    this.min = log ? Math.min(0.01, this.max / 10) : 0;  // a log axis starts at 0.01 (or a decade below the top)
    this.t0 = t[0];
    this.t1 = t[t.length - 1] > t[0] ? t[t.length - 1] : t[0] + 1;
    this.canvas.addEventListener('pointerdown', (e) => {
      const r = this.canvas.getBoundingClientRect();
      onSeek(this.t0 + ((e.clientX - r.left - 34) / (r.width - 40)) * (this.t1 - this.t0));
    }, { signal });
    this.cache = null;
  }

  draw(time) {
    const c = this.canvas;
    const dpr = window.devicePixelRatio || 1;
    const w = Math.max(1, Math.round(c.clientWidth * dpr));
    const h = Math.max(1, Math.round(c.clientHeight * dpr));
    if (c.width !== w || c.height !== h || !this.cache) {
      c.width = w;
      c.height = h;
      this.cache = this.render(w, h, dpr);
    }
    const g = c.getContext('2d');
    g.drawImage(this.cache, 0, 0);
    const x = this.x(time, w, dpr);
    g.strokeStyle = '#111';
    g.lineWidth = 1.5 * dpr;
    g.beginPath();
    g.moveTo(x, 4 * dpr);
    g.lineTo(x, h - 16 * dpr);
    g.stroke();
  }

  x(t, w, dpr) {
    return 34 * dpr + ((t - this.t0) / (this.t1 - this.t0)) * (w - 40 * dpr);
  }

  /// The traces without the cursor, drawn once per size into an offscreen canvas.
  render(w, h, dpr) {
    const off = document.createElement('canvas');
    off.width = w;
    off.height = h;
    const g = off.getContext('2d');
    g.fillStyle = '#fff';
    g.fillRect(0, 0, w, h);
    const frac = this.log
      ? (v) => Math.log10(Math.max(v, this.min) / this.min) / Math.log10(this.max / this.min)
      : (v) => v / this.max;
    const y = (v) => h - 16 * dpr - frac(v) * (h - 22 * dpr);
    g.strokeStyle = '#ccc';
    g.lineWidth = dpr;
    g.strokeRect(34 * dpr, 4 * dpr, w - 40 * dpr, h - 20 * dpr);
    g.fillStyle = '#555';
    g.font = `${10 * dpr}px sans-serif`;
    g.fillText(this.max.toPrecision(2), 2 * dpr, 12 * dpr);
    g.fillText(this.log ? String(this.min) : '0', 2 * dpr, h - 16 * dpr);
    g.fillText(this.unit, 2 * dpr, h / 2);
    g.fillText(`${this.t0.toFixed(1)} s`, 34 * dpr, h - 3 * dpr);
    g.fillText(`${this.t1.toFixed(1)} s`, w - 40 * dpr, h - 3 * dpr);
    for (const s of this.series) {
      g.strokeStyle = s.color;
      g.lineWidth = dpr;
      g.beginPath();
      let pen = false;
      for (let k = 0; k < this.t.length; ++k) {
        const v = s.y[k];
        if (!Number.isFinite(v)) {
          pen = false;
          continue;
        }
        const px = this.x(this.t[k], w, dpr);
        const py = y(Math.min(v, this.max));
        if (pen) g.lineTo(px, py);
        else g.moveTo(px, py);
        pen = true;
      }
      g.stroke();
    }
    return off;
  }
}

// ---- the viewer ----

class Viewer {
  constructor(rec) {
    this.rec = rec;
    this.abort = new AbortController();  // every listener of this viewer: removed by dispose()
    this.signal = this.abort.signal;
  }

  /// Build the scene and the controls (dispose() undoes any part of it, also after a failure here).
  init() {
    const rec = this.rec;
    const view = $('view');
    this.renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
    this.renderer.setPixelRatio(window.devicePixelRatio || 1);
    this.renderer.setClearColor(BACKGROUND);
    view.appendChild(this.renderer.domElement);
    this.labels = new CSS2DRenderer();
    this.labels.domElement.style.position = 'absolute';
    this.labels.domElement.style.top = '0';
    this.labels.domElement.style.pointerEvents = 'none';
    view.appendChild(this.labels.domElement);

    this.scene = new THREE.Scene();
    this.scene.add(new THREE.HemisphereLight(0xffffff, 0x8090a0, 2.2));
    const sun = new THREE.DirectionalLight(0xffffff, 1.6);
    sun.position.set(2, -3, 4);
    this.scene.add(sun);

    for (const a of rec.arms) {
      a.baseM = poseMatrix(a.base);
      a.toolM = poseMatrix(a.tool);
      for (const j of a.joints) {
        j.originM = poseMatrix(j.origin);
        j.axisV = new THREE.Vector3(...j.axis);
      }
    }
    this.cell = new THREE.Group();  // everything of the arms (the grid and lights stay outside)
    this.scene.add(this.cell);
    this.bounds = this.measure();
    const extent = Math.max(0.05, this.bounds.radius);
    this.scale = 0.028 * extent;
    this.arms = rec.arms.map((a, k) => new ArmView(a, ARM_COLORS[k % 2], this.scale, this.cell));
    this.parts = rec.parts.map((p) => {
      const m = partMesh(p);
      m.userData.arm = p.arm;
      this.cell.add(m);
      return m;
    });
    const grid = new THREE.GridHelper(4 * extent, 16, 0xc4c8d0, 0xdde0e6);
    grid.rotateX(Math.PI / 2);
    grid.position.set(this.bounds.center.x, this.bounds.center.y, this.bounds.zmin);
    this.scene.add(grid);
    this.grid = grid;
    if (rec.arms.length === 2) {
      this.ghost = triad(3.6 * this.scale, 0.08 * this.scale, 0.45);
      this.cell.add(this.ghost);
      this.graspLine = cylinderBetween(new THREE.Vector3(), new THREE.Vector3(), 0.06 * this.scale,
        new THREE.MeshBasicMaterial({ color: 0x7a3fb0 }));
      this.cell.add(this.graspLine);
    }

    this.camera = new THREE.PerspectiveCamera(40, 1, 0.01 * extent, 100 * extent);
    this.camera.up.set(0, 0, 1);
    this.controls = new OrbitControls(this.camera, this.renderer.domElement);
    this.controls.addEventListener('change', () => this.requestRender());
    if (!Number.isFinite(this.bounds.radius) || !Number.isFinite(this.bounds.center.x + this.bounds.center.y + this.bounds.center.z))
      throw new RecordingError('the cell has no finite size (a pose, joint value or limit near 1e308?)');
    this.home();

    this.time = rec.frames[0][0];
    this.playing = false;
    this.speed = 1;
    this.q = rec.arms.map((a) => rec.frames[0].slice(a.q, a.q + a.n));
    this.setupControls();
    this.resizer = new ResizeObserver(() => this.resize());
    this.resizer.observe(view);
    this.resize();
    this.setTime(this.time);
    requestAnimationFrame((t) => this.loop(t));
  }

  /// Remove everything this viewer added to the page (before another recording is shown).
  dispose() {
    this.disposed = true;
    this.abort.abort();
    if (this.resizer) this.resizer.disconnect();
    if (this.controls) this.controls.dispose();
    if (this.renderer) {
      this.renderer.dispose();
      this.renderer.forceContextLoss();  // browsers keep only a few WebGL contexts alive
    }
    clearPage();
  }

  /// Centre and radius of everything the arms reach in the recording (a sample of frames).
  measure() {
    const box = new THREE.Box3();
    const frames = this.rec.frames;
    const step = Math.max(1, Math.floor(frames.length / 200));
    for (let k = 0; k < frames.length; k += step)
      for (const a of this.rec.arms)
        for (const m of armFrames(a, frames[k].slice(a.q, a.q + a.n))) box.expandByPoint(new THREE.Vector3().setFromMatrixPosition(m));
    if (this.rec.mode === 'pose') {
      // Every pose the sliders reach: a sphere of the arm's reach (its links' lengths) around its base.
      for (const a of this.rec.arms) {
        let reach = Math.hypot(...a.tool.p);
        for (const j of a.joints) {
          reach += Math.hypot(...j.origin.p);
          if (j.type === 'prismatic') {  // the sliders' range: the limits, or +-1 m without them
            const lo = Number.isFinite(j.lower) ? Math.abs(j.lower) : 1;
            const hi = Number.isFinite(j.upper) ? Math.abs(j.upper) : 1;
            reach += Math.max(lo, hi);
          }
        }
        const c = new THREE.Vector3(...a.base.p);
        box.expandByPoint(c.clone().addScalar(reach)).expandByPoint(c.clone().addScalar(-reach));
      }
    }
    const sphere = box.getBoundingSphere(new THREE.Sphere());
    return { center: sphere.center, radius: sphere.radius, zmin: box.min.z };
  }

  /// A close-up of the tool frames (and the parts they hold), looking from the same side as the cell view.
  tools() {
    const pts = this.arms.map((a) => new THREE.Vector3().setFromMatrixPosition(a.frames[a.arm.n + 1]));
    const c = pts.reduce((s, p) => s.add(p), new THREE.Vector3()).divideScalar(pts.length);
    const spread = pts.length > 1 ? pts[0].distanceTo(pts[1]) : 0;
    const d = Math.max(0.4 * this.bounds.radius, 3 * spread, 0.3);
    const dir = this.camera.position.clone().sub(this.controls.target).normalize();
    this.controls.target.copy(c);
    this.camera.position.copy(c).addScaledVector(dir, d);
    this.controls.update();
    this.requestRender();
  }

  home() {
    const c = this.bounds.center;
    const fit = this.rec.mode === 'pose' ? 0.75 : 0.9;  // a reach box's sphere is loose: come closer
    const d = (Math.max(0.05, this.bounds.radius) / Math.sin(THREE.MathUtils.degToRad(20))) * fit;
    const dir = new THREE.Vector3(1.1, -1.7, 0.9).normalize();
    this.camera.position.copy(c).addScaledVector(dir, d);
    this.controls.target.copy(c);
    this.controls.update();
  }

  setupControls() {
    const rec = this.rec;
    $('title').textContent = rec.title || 'coopkin viewer';
    document.title = (rec.title || 'coopkin') + ' - coopkin viewer';
    const slider = $('time');
    const signal = this.signal;
    $('view-cell').addEventListener('click', () => {
      this.home();
      this.requestRender();
    }, { signal });
    $('view-tools').addEventListener('click', () => this.tools(), { signal });
    if (rec.mode === 'pose') {
      $('controls').style.display = 'none';
      this.jointSliders();
    } else {
      slider.min = String(rec.frames[0][0]);
      slider.max = String(rec.frames[rec.frames.length - 1][0]);
      slider.addEventListener('input', () => {
        this.playing = false;
        $('play').textContent = 'Play';
        this.setTime(Number(slider.value));
      }, { signal });
      $('play').addEventListener('click', () => {
        if (!this.playing && this.time >= rec.frames[rec.frames.length - 1][0]) this.setTime(rec.frames[0][0]);
        this.playing = !this.playing;
        $('play').textContent = this.playing ? 'Pause' : 'Play';
        this.last = undefined;
      }, { signal });
      $('speed').addEventListener('change', () => {
        this.speed = Number($('speed').value);
      }, { signal });
      this.traces();
    }
  }

  jointSliders() {
    const box = $('joints');
    this.sliders = [];
    this.rec.arms.forEach((a, k) => {
      const h = document.createElement('h2');
      h.textContent = `${a.name}: ${a.n} joints`;
      box.appendChild(h);
      this.sliders.push(a.joints.map((j, i) => {
        const row = document.createElement('label');
        const name = document.createElement('span');
        name.textContent = j.name;
        const input = document.createElement('input');
        input.type = 'range';
        input.step = 'any';
        const span = j.type === 'revolute' ? Math.PI : 1;  // a joint without limits: +-pi rad or +-1 m shown
        input.min = String(Number.isFinite(j.lower) ? j.lower : -span);
        input.max = String(Number.isFinite(j.upper) ? j.upper : span);
        input.value = String(this.q[k][i]);
        input.dataset.arm = String(k);
        input.dataset.joint = String(i);
        input.setAttribute('aria-label', `${a.name} ${j.name}`);
        const val = document.createElement('span');
        val.className = 'val';
        const show = () => {
          val.textContent = j.type === 'revolute' ? `${((this.q[k][i] * 180) / Math.PI).toFixed(1)}°` : `${(this.q[k][i] * 1000).toFixed(1)} mm`;
        };
        input.addEventListener('input', () => {
          this.q[k][i] = Number(input.value);
          show();
          this.pose();
        }, { signal: this.signal });
        show();
        row.append(name, input, val);
        box.appendChild(row);
        return input;
      }));
    });
  }

  traces() {
    const rec = this.rec;
    const t = rec.frames.map((f) => f[0]);
    const box = $('traces');
    const seek = (time) => {
      this.playing = false;
      $('play').textContent = 'Play';
      this.setTime(time);
    };
    this.traceViews = [];
    const mis = rec.frames.map((f) => 1e3 * f[rec.misalignment]);
    const truth = rec.frames.map((f) => 1e3 * f[rec.true_misalignment]);
    if (mis.some(Number.isFinite) || truth.some(Number.isFinite)) {
      this.traceViews.push(new Trace(box, 'Misalignment', [
        { name: 'measured', color: '#2f6db5', y: mis },
        { name: 'true', color: '#c0562f', y: truth },
      ], 'mm (log)', t, seek, true, this.signal));
    }
    const palette = ['#1f77b4', '#ff7f0e', '#2ca02c', '#d62728', '#9467bd', '#8c564b', '#e377c2', '#7f7f7f'];
    rec.arms.forEach((a) => {
      const series = a.joints.map((j, i) => ({
        name: j.name,
        color: palette[i % palette.length],
        y: rec.frames.map((f) => {
          const v = Math.abs(f[a.qdot + i]);
          return Number.isFinite(j.velocity) && j.velocity > 0 ? (100 * v) / j.velocity : v;
        }),
      }));
      const limited = a.joints.filter((j) => Number.isFinite(j.velocity) && j.velocity > 0).length;
      const unit = limited === a.n ? '% of limit' : limited === 0 ? 'rad/s, m/s' : '% of limit; rad/s, m/s without one';
      this.traceViews.push(new Trace(box, `${a.name} joint speeds`, series, unit, t, seek, false, this.signal));
    });
  }

  setTime(time) {
    const rec = this.rec;
    this.time = Math.min(Math.max(time, rec.frames[0][0]), rec.frames[rec.frames.length - 1][0]);
    this.frame = frameAt(rec.frames, this.time);
    const f = rec.frames[this.frame];
    this.q = rec.arms.map((a) => f.slice(a.q, a.q + a.n));
    this.flags = rec.arms.map((a) => f.slice(a.flags, a.flags + a.n).map((v) => (Number.isFinite(v) ? v : 0)));
    $('time').value = String(this.time);
    const stage = f[1];
    $('stage').textContent = Number.isInteger(stage) && stage >= 0 && stage < rec.stages.length ? `stage: ${rec.stages[stage]}` : '';
    $('clock').textContent = rec.mode === 'pose' ? '' : `t = ${(this.time - rec.frames[0][0]).toFixed(2)} s of ${rec.duration.toFixed(2)} s` +
      (rec.dropped > 0 ? ` (${rec.dropped} frames dropped while recording)` : '') +
      (rec.cut ? ` (${rec.cut})` : '');
    this.pose();
  }

  /// Place everything at the current joint values.
  pose() {
    const rec = this.rec;
    const F = this.arms.map((v, k) => v.update(this.q[k], rec.mode === 'pose' ? null : this.flags[k]));
    for (const p of this.parts) {
      const T = F[p.userData.arm][rec.arms[p.userData.arm].n + 1].clone().multiply(p.userData.inTool);
      setFromMatrix(p, T);
    }
    if (this.ghost) {
      const f = rec.frames[this.frame];
      const g = f.slice(rec.grasp, rec.grasp + 7);
      const hasGrasp = rec.mode !== 'pose' && g.every(Number.isFinite);
      this.ghost.visible = hasGrasp;
      this.graspLine.visible = hasGrasp;
      const master = F[0][rec.arms[0].n + 1];
      const slave = F[1][rec.arms[1].n + 1];
      if (hasGrasp) {
        const G = new THREE.Matrix4().compose(new THREE.Vector3(g[0], g[1], g[2]), new THREE.Quaternion(g[3], g[4], g[5], g[6]), new THREE.Vector3(1, 1, 1));
        const want = master.clone().multiply(G);
        setFromMatrix(this.ghost, want);
        const pm = new THREE.Vector3().setFromMatrixPosition(master);
        const ps = new THREE.Vector3().setFromMatrixPosition(slave);
        this.graspLine.userData.update(pm, ps);
        const gap = new THREE.Vector3().setFromMatrixPosition(want).distanceTo(ps);
        $('closure').textContent = `grasp gap (model) ${(1e3 * gap).toFixed(2)} mm`;
      } else {
        $('closure').textContent = '';
      }
    }
    this.requestRender();
  }

  requestRender() {
    this.dirty = true;
  }

  resize() {
    const view = $('view');
    const w = Math.max(1, view.clientWidth);
    const h = Math.max(1, view.clientHeight);
    this.renderer.setSize(w, h);
    this.labels.setSize(w, h);
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
    this.requestRender();
    if (this.traceViews) for (const t of this.traceViews) t.cache = null;
  }

  render() {
    this.renderer.render(this.scene, this.camera);
    this.labels.render(this.scene, this.camera);
    if (this.traceViews) for (const t of this.traceViews) t.draw(this.time);
    this.dirty = false;
    this.renders = (this.renders || 0) + 1;
  }

  loop(now) {
    if (this.disposed) return;
    if (this.playing) {
      if (this.last !== undefined) {
        const end = this.rec.frames[this.rec.frames.length - 1][0];
        const t = this.time + ((now - this.last) / 1000) * this.speed;
        this.setTime(t);
        if (t >= end) {
          this.playing = false;
          $('play').textContent = 'Play';
        }
      }
      this.last = now;
    }
    if (this.dirty) this.render();
    requestAnimationFrame((t) => this.loop(t));
  }
}

// ---- page start: the embedded recording, or one the user opens ----

/// The page without any viewer: the view holds only the message box, the panels are empty.
function clearPage() {
  for (const el of [...$('view').children]) if (el.id !== 'error') el.remove();
  $('joints').replaceChildren();
  $('traces').replaceChildren();
  $('controls').style.display = '';
  for (const id of ['stage', 'closure', 'clock']) $(id).textContent = '';
  $('title').textContent = 'coopkin viewer';
}

function showError(err) {
  const box = $('error');
  box.style.display = 'block';
  box.innerHTML = '<h2>This recording cannot be shown</h2><p></p><pre></pre>';
  box.querySelector('p').textContent = err instanceof RecordingError ? err.message : `viewer error: ${err && err.message}`;
  box.querySelector('pre').textContent =
    'Write a recording with --replay FILE (or coopkin::replay::Recorder), then open it here or with --html. See docs/viewer.md.';
  window.coopkinViewer.error = box.querySelector('p').textContent;
  window.coopkinViewer.state = 'error';
}

function start(text) {
  if (window.coopkinViewer.viewer) window.coopkinViewer.viewer.dispose();  // another recording replaces it
  window.coopkinViewer = { state: 'loading' };
  let v;
  try {
    const rec = parseRecording(text);
    $('error').style.display = 'none';
    v = new Viewer(rec);
    v.init();
    const api = window.coopkinViewer;
    api.viewer = v;
    api.state = 'ready';
    api.mode = rec.mode;
    api.frameCount = rec.frames.length;
    api.stages = rec.stages;
    api.setTime = (t) => v.setTime(t);
    api.time = () => v.time;
    api.frameTime = (k) => rec.frames[k][0];
    api.setArmsVisible = (on) => {
      v.cell.visible = on;
      v.render();
    };
    api.setLabelsVisible = (on) => {
      v.labels.domElement.style.visibility = on ? 'visible' : 'hidden';
      v.render();
    };
    api.renderNow = () => v.render();
    api.stageText = () => $('stage').textContent;
    /// camera.projectionMatrix * camera.matrixWorldInverse (column-major) and the canvas's place on the page.
    api.camera = () => {
      v.camera.updateMatrixWorld();
      const m = new THREE.Matrix4().multiplyMatrices(v.camera.projectionMatrix, v.camera.matrixWorldInverse);
      const r = v.renderer.domElement.getBoundingClientRect();
      return { viewProjection: m.elements.slice(), rect: { x: r.left, y: r.top, width: r.width, height: r.height } };
    };
    api.background = BACKGROUND;
  } catch (e) {
    if (v) v.dispose();
    window.coopkinViewer = { state: 'loading' };
    showError(e);
  }
}

window.coopkinViewer = { state: 'loading' };
const embedded = $('coopkin-recording').textContent;
const marker = /^\/\*COOPKIN_RECORDING\*\/$/;  // a regular expression: the template holds the marker text once
$('open').addEventListener('change', (e) => {
  const file = e.target.files && e.target.files[0];
  if (!file) return;
  file.text().then((t) => start(t), (err) => showError(new RecordingError(`${file.name}: ${err.message}`)));
});
if (marker.test(embedded.trim())) {
  window.coopkinViewer.state = 'empty';
  const box = $('error');
  box.style.display = 'block';
  box.style.background = '#f5f8ff';
  box.style.color = '#1d2330';
  box.style.borderColor = '#9db3d8';
  box.innerHTML = '<h2>No recording in this page</h2><p>Open a recording written with <code>--replay FILE</code> (button above), or write a page with a recording in it with <code>--html FILE</code>. See docs/viewer.md.</p>';
} else {
  start(embedded);
}
