// The replay viewer (mpc_sim::replay): reads the run embedded in the page, builds a three.js
// scene (z up, metres, the map frame) and shows one control step at a time. The robot's links
// are placed by the page's own forward kinematics of the URDF tree, from the step's state, in
// double precision; window.replay exposes it to tests (docs/replay.md).
(function () {
  'use strict';
  const T = MPC_THREE;

  // ---- decoding ---------------------------------------------------------------------------
  function bytes(b64) {
    const s = atob(b64 || '');
    const out = new Uint8Array(s.length);
    for (let i = 0; i < s.length; i++) out[i] = s.charCodeAt(i);
    return out;
  }
  const f32 = (b64) => new Float32Array(bytes(b64).buffer);
  const i16 = (b64) => new Int16Array(bytes(b64).buffer);

  /** Per-step slices of a packed point series {count, data}: offsets[k] .. offsets[k + 1]. */
  function series(packed) {
    const data = f32(packed.data);
    const offsets = [0];
    for (const c of packed.count) offsets.push(offsets[offsets.length - 1] + c);
    return { data, offsets, at: (k) => data.subarray(3 * offsets[k], 3 * offsets[k + 1]) };
  }

  function decodeTrack(t) {
    const sensed = { steps: t.sensed.step, frames: [] };
    const raw = i16(t.sensed.data);
    let at = 0;
    for (const c of t.sensed.count) {
      const f = new Float32Array(3 * c);
      for (let i = 0; i < 3 * c; i++) f[i] = raw[at + i] / 100;
      at += 3 * c;
      sensed.frames.push(f);
    }
    return {
      name: t.name, dt: t.dt, steps: t.steps, t: t.t, x: t.x, solveMs: t.solve_ms, newton: t.newton,
      status: t.status, clearance: t.clearance, ee: t.ee ? f32(t.ee) : null,
      spheres: series(t.spheres), planBase: series(t.plan_base), planEe: series(t.plan_ee),
      used: series(t.used), sensed,
    };
  }

  // ---- kinematics (double precision, the URDF's conventions) -------------------------------
  /** Rz(yaw) Ry(pitch) Rx(roll) with translation xyz, as a Matrix4. */
  function origin(xyz, rpy) {
    const [r, p, y] = rpy;
    const [sr, cr, sp, cp, sy, cy] = [Math.sin(r), Math.cos(r), Math.sin(p), Math.cos(p), Math.sin(y), Math.cos(y)];
    return new T.Matrix4().set(
      cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr, xyz[0],
      sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr, xyz[1],
      -sp, cp * sr, cp * cr, xyz[2],
      0, 0, 0, 1);
  }

  /** The joint's motion at value v: a rotation about or a translation along its unit axis. */
  function motion(joint, v) {
    const n = Math.hypot(joint.axis[0], joint.axis[1], joint.axis[2]) || 1;
    const [x, y, z] = joint.axis.map((a) => a / n);
    if (joint.type === 'prismatic') return new T.Matrix4().makeTranslation(x * v, y * v, z * v);
    const [s, c] = [Math.sin(v), Math.cos(v)];
    const t = 1 - c;
    return new T.Matrix4().set(
      t * x * x + c, t * x * y - s * z, t * x * z + s * y, 0,
      t * x * y + s * z, t * y * y + c, t * y * z - s * x, 0,
      t * x * z - s * y, t * y * z + s * x, t * z * z + c, 0,
      0, 0, 0, 1);
  }

  /** Every link's pose relative to the URDF's root at state x (a joint no state drives: 0). */
  function linkPoses(model, x) {
    const poses = new Array(model.links.length).fill(null);
    const pose = (i) => {
      if (poses[i]) return poses[i];
      const l = model.links[i];
      let m = new T.Matrix4();
      if (l.parent !== null && l.joint) {
        m = pose(l.parent).clone().multiply(origin(l.joint.xyz, l.joint.rpy));
        if (l.joint.type !== 'fixed') {
          const q = l.joint.var === null ? null : x[l.joint.var];
          const v = q === null || q === undefined ? 0 : l.joint.multiplier * q + l.joint.offset;
          m.multiply(motion(l.joint, v));
        }
      }
      poses[i] = m;
      return m;
    };
    for (let i = 0; i < model.links.length; i++) pose(i);
    return poses;
  }

  /** The map frame's pose of the base at state x (the first three states, for a moving base). */
  function basePose(model, x) {
    if (!model.moving_base) return new T.Matrix4();
    return origin([x[0], x[1], 0], [0, 0, x[2]]);
  }

  /** Where the chain's root sits: the base pose times the spec's `base.root_offset`. */
  function rootPose(model, base) {
    const o = model.root_offset || [0, 0, 0];
    return base.clone().multiply(new T.Matrix4().makeTranslation(o[0], o[1], o[2]));
  }

  // ---- the scene ---------------------------------------------------------------------------
  const COLORS = {
    link: 0x8a94a6, sphere: 0x2f80ed, base: 0x27ae60, box: 0xc8a26b, wall: 0x9aa3ad, sensed: 0x5b6b7f,
    used: 0xff5a1f, target: 0xd0021b, basePath: 0x1f7a4d, eePath: 0x7b3fe4, plan: 0x00a3c4,
  };

  function material(color, opacity) {
    return new T.MeshLambertMaterial({ color, transparent: opacity < 1, opacity, depthWrite: opacity >= 1 });
  }

  /** A mesh of one URDF shape in its link's frame (cylinders and capsules along z). */
  function shapeMesh(s, mat) {
    let g;
    let along = null;
    if (s.kind === 'box') g = new T.BoxGeometry(s.size[0], s.size[1], s.size[2]);
    else if (s.kind === 'sphere') g = new T.SphereGeometry(s.radius, 16, 10);
    else if (s.kind === 'cylinder') { g = new T.CylinderGeometry(s.radius, s.radius, s.length, 18); along = [0, 0, 1]; }
    else if (s.kind === 'capsule') { g = new T.CapsuleGeometry(s.radius, s.length, 4, 12); along = [0, 0, 1]; }
    else if (s.kind === 'segment') {
      // The fallback for mesh-only links: a capsule from one joint origin to the next.
      const d = new T.Vector3().fromArray(s.to).sub(new T.Vector3().fromArray(s.from));
      const len = d.length();
      g = len > 1e-9 ? new T.CapsuleGeometry(s.radius, len, 4, 10) : new T.SphereGeometry(s.radius, 12, 8);
      const mesh = new T.Mesh(g, mat);
      mesh.position.fromArray(s.from).addScaledVector(d, 0.5);
      if (len > 1e-9) mesh.quaternion.setFromUnitVectors(new T.Vector3(0, 1, 0), d.normalize());
      return mesh;
    } else return null;
    const mesh = new T.Mesh(g, mat);
    const m = origin(s.xyz, s.rpy);
    // three.js builds cylinders and capsules along y; URDF's are along z.
    if (along) m.multiply(new T.Matrix4().makeRotationX(Math.PI / 2));
    mesh.matrixAutoUpdate = false;
    mesh.matrix.copy(m);
    return mesh;
  }

  function line(color, opacity, capacity) {
    const g = new T.BufferGeometry();
    g.setAttribute('position', new T.BufferAttribute(new Float32Array(3 * Math.max(capacity, 1)), 3));
    g.setDrawRange(0, 0);
    const l = new T.Line(g, new T.LineBasicMaterial({ color, transparent: opacity < 1, opacity }));
    l.frustumCulled = false;
    return l;
  }

  function points(color, size, capacity) {
    const g = new T.BufferGeometry();
    g.setAttribute('position', new T.BufferAttribute(new Float32Array(3 * Math.max(capacity, 1)), 3));
    g.setDrawRange(0, 0);
    const p = new T.Points(g, new T.PointsMaterial({ color, size, sizeAttenuation: true }));
    p.frustumCulled = false;
    return p;
  }

  /** Writes `values` (a flat xyz array) into a line's or points' buffer and shows them. */
  function setPositions(obj, values, count) {
    const attr = obj.geometry.getAttribute('position');
    let n = Math.min(count, attr.count);
    attr.array.set(values.subarray ? values.subarray(0, 3 * n) : values.slice(0, 3 * n));
    attr.needsUpdate = true;
    obj.geometry.setDrawRange(0, n);
  }

  function buildWorld(world, group) {
    // Unlit, translucent: cheap to draw over much of the screen, even in a software renderer.
    const boxMat = new T.MeshBasicMaterial({ color: COLORS.box, transparent: true, opacity: 0.5, depthWrite: false });
    for (const [x0, x1, y0, y1, z0, z1] of world.boxes) {
      const m = new T.Mesh(new T.BoxGeometry(x1 - x0, y1 - y0, z1 - z0), boxMat);
      m.position.set((x0 + x1) / 2, (y0 + y1) / 2, (z0 + z1) / 2);
      group.add(m);
      const e = new T.LineSegments(new T.EdgesGeometry(m.geometry), new T.LineBasicMaterial({ color: 0x7a5a2a }));
      e.position.copy(m.position);
      group.add(e);
    }
    const wallMat = new T.MeshBasicMaterial({ color: COLORS.wall, transparent: true, opacity: 0.14, depthWrite: false });
    for (const [x0, y0, x1, y1] of world.walls) {
      const len = Math.hypot(x1 - x0, y1 - y0);
      const m = new T.Mesh(new T.BoxGeometry(len, 0.04, world.wall_height), wallMat);
      m.position.set((x0 + x1) / 2, (y0 + y1) / 2, world.wall_height / 2);
      m.rotation.z = Math.atan2(y1 - y0, x1 - x0);
      group.add(m);
    }
  }

  function buildRobot(model, group) {
    const mat = material(COLORS.link, 1);
    const links = model.links.map((l) => {
      const g = new T.Group();
      g.name = l.name;
      g.matrixAutoUpdate = false;
      for (const s of l.shapes) {
        const mesh = shapeMesh(s, mat);
        if (mesh) g.add(mesh);
      }
      group.add(g);
      return g;
    });
    // A moving base without a URDF (the seed's Fetch), or whose root link has no shapes: a disc
    // of its clearance radius, with a heading.
    let base = null;
    const root = model.chain_root === null || model.chain_root === undefined ? null : model.chain_root;
    const bare = model.links.length === 0 || (root !== null && model.links[root].shapes.length === 0);
    if (bare && model.moving_base) {
      base = new T.Group();
      base.matrixAutoUpdate = false;
      const r = model.base_radius || 0.3;
      const disc = new T.Mesh(new T.CylinderGeometry(r, r, 0.3, 32), material(COLORS.link, model.links.length ? 0.5 : 1));
      disc.rotation.x = Math.PI / 2;
      disc.position.z = 0.15;
      base.add(disc);
      const nose = new T.Mesh(new T.BoxGeometry(r, 0.06, 0.04), material(0x333a44, 1));
      nose.position.set(r / 2, 0, 0.32);
      base.add(nose);
      group.add(base);
    }
    return { links, base };
  }

  /** Whether WebGL here renders in software. */
  function softwareRenderer() {
    try {
      const gl = document.createElement('canvas').getContext('webgl2');
      const info = gl && gl.getExtension('WEBGL_debug_renderer_info');
      const name = info ? String(gl.getParameter(info.UNMASKED_RENDERER_WEBGL)) : '';
      const lose = gl && gl.getExtension('WEBGL_lose_context');
      if (lose) lose.loseContext();
      return /swiftshader|llvmpipe|softpipe|software/i.test(name);
    } catch (e) {
      return false;
    }
  }

  // ---- the viewer --------------------------------------------------------------------------
  function main() {
    const data = JSON.parse(document.getElementById('replay-data').textContent);
    const model = data.robot;
    const tracks = data.tracks.map(decodeTrack);
    document.title = data.title;
    document.getElementById('title').textContent = data.title;

    const view = document.getElementById('view');
    // Multisampling triples the cost of a frame in a software renderer (SwiftShader, llvmpipe):
    // there the page draws without it, to keep playback smooth.
    const software = softwareRenderer();
    const renderer = new T.WebGLRenderer({ antialias: !software });
    renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, 2));
    renderer.setSize(view.clientWidth, view.clientHeight);
    view.appendChild(renderer.domElement);
    const scene = new T.Scene();
    scene.background = new T.Color(0xf4f5f7);
    scene.add(new T.HemisphereLight(0xffffff, 0x8d8d8d, 2.2));
    const sun = new T.DirectionalLight(0xffffff, 1.6);
    sun.position.set(3, -4, 6);
    scene.add(sun);
    const camera = new T.PerspectiveCamera(45, view.clientWidth / view.clientHeight, 0.02, 500);
    camera.up.set(0, 0, 1);
    const controls = new T.OrbitControls(camera, renderer.domElement);
    controls.enableDamping = false;

    // Layers: each a group, toggled by a checkbox.
    const layerNames = ['robot', 'spheres', 'base circles', 'world', 'sensed points', 'used points',
      'targets', 'paths', 'plan'];
    const layers = {};
    for (const name of layerNames) {
      layers[name] = new T.Group();
      layers[name].name = name;
      scene.add(layers[name]);
    }
    const grid = new T.GridHelper(40, 80, 0xb5bcc6, 0xdde1e6);
    grid.rotation.x = Math.PI / 2;
    grid.position.z = -0.001;
    layers.world.add(grid);
    buildWorld(data.world, layers.world);
    const robot = buildRobot(model, layers.robot);
    const root = model.chain_root === null || model.chain_root === undefined ? null : model.chain_root;

    // Targets.
    for (const p of data.targets) {
      const s = new T.Mesh(new T.SphereGeometry(0.03, 16, 10), material(COLORS.target, 1));
      s.position.fromArray(p);
      layers.targets.add(s);
      const ring = new T.Mesh(new T.TorusGeometry(0.06, 0.006, 6, 32), material(COLORS.target, 1));
      ring.position.fromArray(p);
      layers.targets.add(ring);
    }

    // Per-track objects, shown for the current track only.
    const maxSteps = Math.max(...tracks.map((t) => t.steps), 1);
    const maxPlan = Math.max(...data.tracks.map((t) => t.plan_stages), 1);
    const basePath = line(COLORS.basePath, 1, maxSteps);
    const eePath = line(COLORS.eePath, 1, maxSteps);
    layers.paths.add(basePath, eePath);
    const planBase = line(COLORS.plan, 0.8, maxPlan);
    const planEe = line(COLORS.plan, 0.8, maxPlan);
    layers.plan.add(planBase, planEe);
    const maxSensed = Math.max(1, ...tracks.flatMap((t) => t.sensed.frames.map((f) => f.length / 3)));
    const sensed = points(COLORS.sensed, 0.025, maxSensed);
    layers['sensed points'].add(sensed);
    const maxUsed = Math.max(1, ...tracks.map((t) => Math.max(0, ...t.used.offsets.slice(1).map((o, k) => o - t.used.offsets[k]))));
    const used = points(COLORS.used, 0.09, maxUsed);
    layers['used points'].add(used);
    const radii = model.sphere_radii || [];
    const sphereMeshes = radii.map((r) => {
      const m = new T.Mesh(new T.SphereGeometry(r, 18, 12), material(COLORS.sphere, 0.28));
      layers.spheres.add(m);
      return m;
    });
    const circles = (model.base_points || []).map((b) => {
      const pts = [];
      for (let i = 0; i <= 48; i++) {
        const a = (2 * Math.PI * i) / 48;
        pts.push(new T.Vector3(b.radius * Math.cos(a), b.radius * Math.sin(a), 0.005));
      }
      const c = new T.Line(new T.BufferGeometry().setFromPoints(pts), new T.LineBasicMaterial({ color: COLORS.base }));
      c.matrixAutoUpdate = false;
      layers['base circles'].add(c);
      return { c, offset: b.offset };
    });

    let track = tracks[0];
    let step = 0;

    /** Fills the executed paths of the current track (drawn up to the current step). */
    function fillPaths() {
      const bp = new Float32Array(3 * track.steps);
      for (let k = 0; k < track.steps; k++) {
        const x = track.x[k];
        if (model.moving_base) bp.set([x[0], x[1], 0.01], 3 * k);
      }
      setPositions(basePath, bp, model.moving_base ? track.steps : 0);
      setPositions(eePath, track.ee || new Float32Array(0), track.ee ? track.steps : 0);
    }

    function latestSensed(k) {
      let best = -1;
      const s = track.sensed.steps;
      for (let i = 0; i < s.length && s[i] <= k; i++) best = i;
      return best < 0 ? new Float32Array(0) : track.sensed.frames[best];
    }

    /** Places the robot and its base circles at state x. */
    function placeRobot(x) {
      const base = basePose(model, x);
      if (robot.base) robot.base.matrix.copy(base);
      if (robot.links.length) {
        const poses = linkPoses(model, x);
        const rootInv = root === null ? new T.Matrix4() : poses[root].clone().invert();
        const toMap = rootPose(model, base).multiply(rootInv);
        robot.links.forEach((g, i) => g.matrix.multiplyMatrices(toMap, poses[i]));
      }
      for (const { c, offset } of circles) {
        c.matrix.copy(base).multiply(new T.Matrix4().makeTranslation(offset[0], offset[1], 0));
      }
    }

    /** Shows step k of the current track: the robot at the state its solve started from. */
    function seek(k) {
      step = Math.max(0, Math.min(track.steps - 1, Math.round(Number(k) || 0)));
      placeRobot(track.x[step]);
      const sc = track.spheres.at(step);
      sphereMeshes.forEach((m, i) => {
        m.visible = 3 * i + 2 < sc.length;
        if (m.visible) m.position.set(sc[3 * i], sc[3 * i + 1], sc[3 * i + 2]);
      });
      basePath.geometry.setDrawRange(0, model.moving_base ? step + 1 : 0);
      eePath.geometry.setDrawRange(0, track.ee ? step + 1 : 0);
      const pb = track.planBase.at(step);
      const flat = new Float32Array(pb.length);
      for (let i = 0; i < pb.length; i += 3) flat.set([pb[i], pb[i + 1], 0.02], i);
      setPositions(planBase, flat, pb.length / 3);
      const pe = track.planEe.at(step);
      setPositions(planEe, pe, pe.length / 3);
      const s = latestSensed(step);
      setPositions(sensed, s, s.length / 3);
      const u = track.used.at(step);
      setPositions(used, u, u.length / 3);
      if (!playing) clock = step * track.dt;
      slider.value = String(step);
      showReadout();
      dirty = true;
    }

    const fmt = (v, d) => (v === null || v === undefined || !Number.isFinite(v) ? '—' : v.toFixed(d));
    function showReadout() {
      const k = step;
      const status = track.status[k];
      const bad = status !== 'Converged' ? ' class="bad"' : '';
      document.getElementById('readout').innerHTML =
        `t ${fmt(track.t[k], 2)} s   step ${k + 1} / ${track.steps}\n` +
        `solve ${fmt(track.solveMs[k], 2)} ms   Newton steps ${track.newton[k]}\n` +
        `status <span${bad}>${status.replace(/[^A-Za-z0-9 ]/g, '')}</span>\n` +
        `smallest clearance ${fmt(track.clearance[k], 3)} m`;
    }

    // Controls.
    const slider = document.getElementById('time');
    const playButton = document.getElementById('play');
    const speed = document.getElementById('speed');
    const modeSelect = document.getElementById('mode');
    tracks.forEach((t, i) => modeSelect.add(new Option(t.name, String(i))));
    modeSelect.disabled = tracks.length < 2;
    let playing = false;
    let clock = 0;
    let last = null;
    function setPlaying(on) {
      if (on && step >= track.steps - 1) seek(0);
      playing = on;
      playButton.textContent = on ? 'Pause' : 'Play';
      last = null;
      clock = step * track.dt;
    }
    function setTrack(i) {
      track = tracks[Math.max(0, Math.min(tracks.length - 1, i))];
      modeSelect.value = String(tracks.indexOf(track));
      slider.max = String(track.steps - 1);
      fillPaths();
      seek(Math.min(step, track.steps - 1));
      api.steps = track.steps;
    }
    playButton.addEventListener('click', () => setPlaying(!playing));
    slider.addEventListener('input', () => { setPlaying(false); seek(slider.value); });
    modeSelect.addEventListener('change', () => setTrack(Number(modeSelect.value)));
    window.addEventListener('keydown', (e) => {
      if (e.target && e.target.tagName === 'SELECT') return;
      if (e.key === ' ') { e.preventDefault(); setPlaying(!playing); }
      else if (e.key === 'ArrowRight') { setPlaying(false); seek(step + 1); }
      else if (e.key === 'ArrowLeft') { setPlaying(false); seek(step - 1); }
    });
    // A toggle for each layer that has something to show in this run.
    const hasAny = (key) => tracks.some((t) => t[key].data.length > 0);
    const present = {
      robot: model.links.length > 0 || !!robot.base,
      spheres: radii.length > 0,
      'base circles': circles.length > 0,
      world: true,
      'sensed points': tracks.some((t) => t.sensed.frames.some((f) => f.length > 0)),
      'used points': hasAny('used'),
      targets: data.targets.length > 0,
      paths: model.moving_base || tracks.some((t) => t.ee),
      plan: hasAny('planBase') || hasAny('planEe'),
    };
    const shown = layerNames.filter((n) => present[n]);
    const fieldset = document.getElementById('layers');
    for (const name of shown) {
      const label = document.createElement('label');
      const box = document.createElement('input');
      box.type = 'checkbox';
      box.checked = true;
      box.id = 'layer-' + name.replace(/ /g, '-');
      box.addEventListener('change', () => { layers[name].visible = box.checked; dirty = true; });
      label.append(box, ' ' + name);
      fieldset.appendChild(label);
    }

    // The camera frames the world and the run.
    const bounds = new T.Box3();
    for (const [x0, x1, y0, y1, z0, z1] of data.world.boxes) bounds.expandByPoint(new T.Vector3(x0, y0, z0)).expandByPoint(new T.Vector3(x1, y1, z1));
    for (const t of tracks) {
      for (const x of t.x) if (model.moving_base) bounds.expandByPoint(new T.Vector3(x[0], x[1], 0));
      for (let i = 0; t.ee && i + 2 < t.ee.length; i += 3) bounds.expandByPoint(new T.Vector3(t.ee[i], t.ee[i + 1], t.ee[i + 2]));
    }
    // The walls only when nothing else gives the run's extent (they often enclose a whole room).
    if (bounds.isEmpty()) for (const [x0, y0, x1, y1] of data.world.walls) bounds.expandByPoint(new T.Vector3(x0, y0, 0)).expandByPoint(new T.Vector3(x1, y1, 0));
    for (const p of data.targets) bounds.expandByPoint(new T.Vector3().fromArray(p));
    if (bounds.isEmpty()) bounds.set(new T.Vector3(-1, -1, 0), new T.Vector3(1, 1, 1));
    bounds.expandByPoint(new T.Vector3(bounds.min.x, bounds.min.y, 1.2));
    const center = bounds.getCenter(new T.Vector3());
    const size = Math.max(bounds.getSize(new T.Vector3()).length(), 1.5);
    center.z = Math.min(center.z, 0.6);
    controls.target.copy(center);
    camera.position.set(center.x - 0.32 * size, center.y - 0.7 * size, center.z + 0.55 * size);
    controls.update();
    controls.addEventListener('change', () => { dirty = true; });

    window.addEventListener('resize', () => {
      camera.aspect = view.clientWidth / view.clientHeight;
      camera.updateProjectionMatrix();
      renderer.setSize(view.clientWidth, view.clientHeight);
      dirty = true;
    });

    let dirty = true;
    function frame(now) {
      requestAnimationFrame(frame);
      if (playing) {
        if (last !== null) clock += ((now - last) / 1000) * Number(speed.value);
        last = now;
        const k = Math.floor(clock / track.dt);
        if (k !== step) {
          if (k >= track.steps) { seek(track.steps - 1); setPlaying(false); } else seek(k);
        }
        // Between two steps the robot moves on smoothly: its state interpolated linearly.
        if (playing && step + 1 < track.steps) {
          const a = clock / track.dt - step;
          const [x0, x1] = [track.x[step], track.x[step + 1]];
          placeRobot(x0.map((v, i) => v + a * (x1[i] - v)));
        }
      }
      if (dirty || playing) {
        renderer.render(scene, camera);
        api.frames += 1;
        dirty = false;
      }
    }

    /** The plan's drawn length at step k (m): a plan of a robot at rest is a point. */
    function planLength(k) {
      let len = 0;
      // Base poses are [x, y, theta]: only x and y are lengths.
      for (const [p, dims] of [[track.planBase.at(k), 2], [track.planEe.at(k), 3]]) {
        for (let i = 3; i < p.length; i += 3) {
          len += Math.hypot(p[i] - p[i - 3], p[i + 1] - p[i - 2], dims === 3 ? p[i + 2] - p[i - 1] : 0);
        }
      }
      return len;
    }

    // For tests and for the console: docs/replay.md.
    const api = {
      steps: track.steps,
      frames: 0,
      software,
      // The last frame's draw calls and triangles (three.js's renderer.info).
      drawn: () => ({ calls: renderer.info.render.calls, triangles: renderer.info.render.triangles }),
      seek: (k) => { seek(k); renderer.render(scene, camera); api.frames += 1; return step; },
      step: () => step,
      modes: tracks.map((t) => t.name),
      mode: (name) => { const i = tracks.findIndex((t) => t.name === name); if (i >= 0) setTrack(i); return track.name; },
      state: (k) => track.x[Math.max(0, Math.min(track.steps - 1, k))].slice(),
      links: model.links.map((l) => l.name),
      linkPosition: (name) => {
        const g = robot.links.find((l) => l.name === name);
        if (!g) return null;
        scene.updateMatrixWorld(true);
        return g.getWorldPosition(new T.Vector3()).toArray();
      },
      layers: shown.slice(),
      // What each layer draws at step k (for tests: a toggle is checked where it shows something).
      counts: (k) => {
        const j = Math.max(0, Math.min(track.steps - 1, k));
        const n = (s) => s.at(j).length / 3;
        const last = track.sensed.steps.filter((i) => i <= j).length - 1;
        return {
          robot: present.robot ? 1 : 0, spheres: n(track.spheres), 'base circles': circles.length,
          world: 1, 'sensed points': last < 0 ? 0 : track.sensed.frames[last].length / 3,
          'used points': n(track.used), targets: data.targets.length,
          paths: present.paths && j > 0 ? j + 1 : 0, plan: Math.round(1000 * planLength(j)),
        };
      },
      setLayer: (name, on) => {
        const box = document.getElementById('layer-' + name.replace(/ /g, '-'));
        if (!box) return false;
        box.checked = !!on;
        box.dispatchEvent(new Event('change'));
        renderer.render(scene, camera);
        return true;
      },
      play: () => setPlaying(true),
      pause: () => setPlaying(false),
      playing: () => playing,
    };
    window.replay = api;
    setTrack(0);
    requestAnimationFrame(frame);
  }

  if (document.readyState === 'loading') document.addEventListener('DOMContentLoaded', main);
  else main();
})();
