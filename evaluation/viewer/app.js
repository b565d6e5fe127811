// maglaunch replay viewer (plain JS; three.js comes as the global THREE from the vendored
// bundle). Inlined into one self-contained page by evaluation/replay.py together with the
// episodes, embedded as JSON in the script element #maglaunch-data (format "maglaunch.viewer"
// version 1: per episode its label, metadata and channels, each channel the base64 of a
// little-endian typed array; see evaluation/replay.py).
//
// Frames. The trajectory file uses the track frame f: x along the track, y to the right,
// z down; quaternions (w, x, y, z) rotate body vectors into f. three.js is y-up. All scene
// content is built in f coordinates inside one group, `fRoot`, whose rotation is +90 deg
// about x: a point (x, y, z)_f appears at three.js world (x, -z, y) (x along the track,
// height up, lateral towards the viewer's right when looking along the track). Bodies are
// groups inside fRoot posed directly with the file's position and quaternion; their meshes
// are meta.scene.parts (envs/scene.py, the list rgb_array draws too), boxes in the body
// frames (cart s, UAV b: x forward, z down) relative to the body's centre of mass; the
// track's parts (bed, rails, posts) are boxes in f.
// fToWorld() is the same mapping for camera poses.
//
// Several episodes: episode k gets its own track copy (the track's parts), cart and UAV in a lane
// shifted by k * laneSpacing to the right (+y_f). The episode selector chooses which one the
// panel, the plots and the cameras follow. All episodes share one clock starting at each
// episode's t = 0; an episode that is shorter holds its last sample.
//
// Time: the scene shows, for each episode, the sample at or just before the current time
// (the rule of envs.recording.Trajectory.at), no interpolation.
//
// Automation: window.maglaunchViewer (play, pause, seek, setCamera, ... and state()); the
// buttons, selectors, scrub bar and keys call the same functions.
(function () {
  "use strict";

  const THREE = window.THREE;
  const DEG = 180 / Math.PI;
  const SPEEDS = [0.1, 0.25, 0.5, 1, 2, 4];
  const PHASES = ["attached", "free flight", "captured", "crashed"];
  const COLORS = ["#e4572e", "#2e86ab", "#3f9e4d", "#f3a712", "#a23b72", "#5b5f97"];
  const VEL_SCALE = 0.08;   // velocity arrow: metres per m/s
  const BODY_X_LEN = 1.0;   // body x axis arrow length [m]
  const EYE_HEIGHT = 1.6;   // nominal standing eye height of a 'local-floor' XR space [m]

  // Camera presets: id, button label. The poses are computed in cameraPose().
  const CAMERAS = [
    { id: "start", label: "fixed at the start" },
    { id: "uav", label: "follow UAV" },
    { id: "cart", label: "follow cart" },
    { id: "track", label: "along the track" },
    { id: "nose", label: "above the UAV's nose" },
    { id: "orbit", label: "free orbit" },
  ];

  // ---------------------------------------------------------------- data
  const DATA = JSON.parse(document.getElementById("maglaunch-data").textContent);
  const TYPED = { float64: Float64Array, float32: Float32Array, int8: Int8Array };

  function base64Bytes(s) {
    const bin = atob(s);
    const out = new Uint8Array(bin.length);
    for (let i = 0; i < bin.length; i++) out[i] = bin.charCodeAt(i);
    return out;
  }

  function decodeChannel(c) {
    // a fresh buffer per channel, so Float64Array is always 8-byte aligned
    return new TYPED[c.dtype](base64Bytes(c.data).buffer);
  }

  const episodes = DATA.episodes.map(function (e, k) {
    const ch = {};
    for (const name in e.channels) ch[name] = decodeChannel(e.channels[name]);
    const n = e.n;
    const reaction = new Float32Array(n);  // |reaction force| per sample
    for (let i = 0; i < n; i++) {
      const fx = ch.reaction_force_f[3 * i], fy = ch.reaction_force_f[3 * i + 1];
      const fz = ch.reaction_force_f[3 * i + 2];
      reaction[i] = Math.sqrt(fx * fx + fy * fy + fz * fz);
    }
    return {
      index: k, label: e.label, meta: e.meta, scene: e.meta.scene, n: n, ch: ch,
      reaction: reaction, duration: ch.t[n - 1], color: COLORS[k % COLORS.length],
      laneY: 0, lane: null, track: null, cart: null, uav: null, arrows: null, shadow: null, tag: null,
      reactionShown: false,
    };
  });

  /** Index of the sample at or just before time t (clipped to the recording). */
  function indexAt(tArr, t) {
    let lo = 0, hi = tArr.length;  // first index with tArr[i] > t, as searchsorted 'right'
    while (lo < hi) {
      const mid = (lo + hi) >> 1;
      if (tArr[mid] <= t) lo = mid + 1; else hi = mid;
    }
    return Math.min(Math.max(lo - 1, 0), tArr.length - 1);
  }

  function vec3(arr, i) { return new THREE.Vector3(arr[3 * i], arr[3 * i + 1], arr[3 * i + 2]); }
  function quat(arr, i) {  // file (w, x, y, z) -> THREE.Quaternion(x, y, z, w)
    return new THREE.Quaternion(arr[4 * i + 1], arr[4 * i + 2], arr[4 * i + 3], arr[4 * i]).normalize();
  }
  function fToWorld(v) { return new THREE.Vector3(v.x, -v.z, v.y); }

  // ---------------------------------------------------------------- state
  const duration = Math.max.apply(null, episodes.map(function (e) { return e.duration; }));
  const view = {
    t: 0, playing: false, speed: 1, camera: "cart", episode: 0, frames: 0, ready: false,
    vr: "pending", dirty: true, lastNow: null, error: null,
  };

  // ---------------------------------------------------------------- renderer and scene
  const stage = document.getElementById("stage");
  let renderer;
  try {
    renderer = new THREE.WebGLRenderer({ antialias: true });
  } catch (err) {
    view.error = "WebGL is not available: " + err.message;
    const msg = document.createElement("p");
    msg.textContent = view.error;
    msg.style.padding = "20px";
    stage.insertBefore(msg, stage.firstChild);
  }
  const canvas = renderer ? renderer.domElement : document.createElement("canvas");
  canvas.id = "view";
  stage.insertBefore(canvas, stage.firstChild);
  if (renderer) {
    renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, 2));
    renderer.outputColorSpace = THREE.SRGBColorSpace;
  }

  const SKY = new THREE.Color("#bcd6ea");
  const scene = new THREE.Scene();
  scene.background = SKY;
  scene.fog = new THREE.Fog(SKY, 250, 1200);
  scene.add(new THREE.HemisphereLight(0xffffff, 0x5d6b4f, 1.6));
  const sun = new THREE.DirectionalLight(0xffffff, 1.6);
  sun.position.set(-30, 80, -50);
  scene.add(sun);

  const fRoot = new THREE.Group();  // track frame f: (x, y, z)_f -> world (x, -z, y)
  fRoot.quaternion.setFromAxisAngle(new THREE.Vector3(1, 0, 0), Math.PI / 2);
  scene.add(fRoot);

  // the camera sits in a rig: presets move the camera itself, or in VR (where the headset
  // drives the camera inside the rig) the rig
  const rig = new THREE.Group();
  scene.add(rig);
  const camera = new THREE.PerspectiveCamera(55, 1, 0.01, 3000);
  rig.add(camera);
  let controls = null;
  if (renderer) {
    controls = new THREE.OrbitControls(camera, canvas);
    controls.enabled = false;
    controls.enableDamping = false;
    controls.addEventListener("change", function () { view.dirty = true; });
  }

  function lambert(color, extra) {
    return new THREE.MeshLambertMaterial(Object.assign({ color: color }, extra || {}));
  }
  function box(size, centre, material) {
    const m = new THREE.Mesh(new THREE.BoxGeometry(size[0], size[1], size[2]), material);
    m.position.set(centre[0], centre[1], centre[2]);
    return m;
  }

  // 2D canvases (labels, plots) drawn on the CPU: where WebGL is software-rendered
  // (SwiftShader), a GPU-backed 2D canvas costs tens of ms to create and to stroke long paths
  function canvas2d(c) { return c.getContext("2d", { willReadFrequently: true }); }

  // text labels: canvas textures on sprites (sprites face the camera, whatever the parent)
  const labelCache = new Map();
  // fixedSize: heightM is then a fraction of the view's height, whatever the distance
  function textSprite(text, heightM, fg, bg, fixedSize) {
    const key = text + "|" + fg + "|" + bg + "|" + !!fixedSize;
    let entry = labelCache.get(key);
    if (!entry) {
      const c = document.createElement("canvas");
      const g = canvas2d(c);
      const font = "600 44px system-ui, sans-serif";
      g.font = font;
      c.width = Math.ceil(g.measureText(text).width + 28);
      c.height = 64;
      g.font = font;
      g.fillStyle = bg;
      g.fillRect(0, 0, c.width, c.height);
      g.fillStyle = fg;
      g.textBaseline = "middle";
      g.fillText(text, 14, 34);
      const tex = new THREE.CanvasTexture(c);
      tex.colorSpace = THREE.SRGBColorSpace;
      entry = { mat: new THREE.SpriteMaterial({ map: tex, depthWrite: false,
        sizeAttenuation: !fixedSize }), aspect: c.width / c.height };
      labelCache.set(key, entry);
    }
    const s = new THREE.Sprite(entry.mat);
    s.scale.set(heightM * entry.aspect, heightM, 1);
    return s;
  }

  /** One body's parts of meta.scene.parts (boxes min_m-max_m in the body frame from its
   * centre of mass: cart s, UAV b; the track in f); parts marked episode_colour in the
   * episode's colour, a part's label (the posts' distances) 0.1 m above its top. */
  function buildBody(parts, body, color) {
    const g = new THREE.Group();
    for (const p of parts.filter(function (q) { return q.body === body; })) {
      if (p.shape !== "box") throw new Error("scene part " + p.name + ": shape " + p.shape + " is not drawn");
      const c = p.episode_colour ? new THREE.Color(color)
        : new THREE.Color().setRGB(p.colour[0], p.colour[1], p.colour[2], THREE.SRGBColorSpace);
      const lo = p.min_m, hi = p.max_m;
      const m = box([0, 1, 2].map(function (k) { return hi[k] - lo[k]; }),
        [0, 1, 2].map(function (k) { return (lo[k] + hi[k]) / 2; }), lambert(c));
      m.name = p.name;
      g.add(m);
      if (p.label) {
        const s = textSprite(p.label, 0.12, "#1d232a", "rgba(255,255,255,0.85)");
        s.name = p.label;
        s.position.set((lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, lo[2] - 0.1);
        g.add(s);
      }
    }
    return g;
  }

  function arrow(color) {
    const a = new THREE.ArrowHelper(new THREE.Vector3(1, 0, 0), new THREE.Vector3(), 1, color);
    for (const m of [a.line.material, a.cone.material]) { m.depthTest = false; m.transparent = true; }
    a.line.renderOrder = a.cone.renderOrder = 10;  // drawn over the bodies
    return a;
  }
  function setArrow(a, origin, dir, len) {
    a.position.copy(origin);
    a.setDirection(dir);
    const head = Math.min(0.25, 0.3 * len);
    a.setLength(len, head, 0.5 * head);
  }

  const laneSpacing = Math.max(3, Math.max.apply(null, episodes.map(function (e) {
    const ys = e.scene.track.rails_y_m;
    return Math.max.apply(null, ys) - Math.min.apply(null, ys) + e.scene.uav.span_m + 2;
  })));
  episodes.forEach(function (ep, k) {
    ep.laneY = k * laneSpacing;
    const lane = new THREE.Group();
    lane.position.set(0, ep.laneY, 0);
    fRoot.add(lane);
    ep.track = buildBody(ep.scene.parts, "track", ep.color);
    ep.cart = buildBody(ep.scene.parts, "cart", ep.color);
    ep.uav = buildBody(ep.scene.parts, "uav", ep.color);
    lane.add(ep.track, ep.cart, ep.uav);
    ep.arrows = { vel: arrow(0x1f77b4), bodyX: arrow(0xd62728), reaction: arrow(0x9400d3) };
    lane.add(ep.arrows.vel, ep.arrows.bodyX, ep.arrows.reaction);
    // blob shadow on the ground under the UAV (helps to judge its height)
    ep.shadow = new THREE.Mesh(new THREE.CircleGeometry(0.5, 24),
      new THREE.MeshBasicMaterial({ color: 0x000000, transparent: true, opacity: 0.3,
        depthWrite: false, side: THREE.DoubleSide }));
    ep.shadow.scale.set(ep.scene.uav.fuselage_length_m, ep.scene.uav.span_m, 1);
    lane.add(ep.shadow);
    if (episodes.length > 1) {  // which episode is which: a label over each UAV
      ep.tag = textSprite(ep.label, 0.045, "#ffffff", ep.color, true);  // 4.5 % of the view
      lane.add(ep.tag);
    }
    ep.lane = lane;
  });

  // ground and grid (world coordinates, the ground at the rails' foot) over all the data
  (function buildGround() {
    let xmin = 0, xmax = 0;
    for (const ep of episodes) {
      xmin = Math.min(xmin, ep.scene.track.start_x_m || 0);
      xmax = Math.max(xmax, (ep.scene.track.start_x_m || 0) + ep.scene.track.length_m);
      for (const name of ["uav_pos_f", "cart_pos_f"]) {
        const a = ep.ch[name];
        for (let i = 0; i < ep.n; i++) {
          if (a[3 * i] < xmin) xmin = a[3 * i];
          if (a[3 * i] > xmax) xmax = a[3 * i];
        }
      }
    }
    // the ground where the physics has it (older files: at the rails' foot)
    const h = episodes[0].scene.track.ground_depth_m || episodes[0].scene.track.rail_height_m;
    const size = Math.ceil((Math.max(xmax - xmin, 100) + 200) / 10) * 10;
    const cx = (xmin + xmax) / 2, cz = (episodes.length - 1) * laneSpacing / 2;
    const ground = new THREE.Mesh(new THREE.PlaneGeometry(size, size), lambert("#8fae7e"));
    ground.rotation.x = -Math.PI / 2;
    ground.position.set(cx, -h - 0.002, cz);
    scene.add(ground);
    const grid = new THREE.GridHelper(size, Math.round(size / 5), 0x6f8a60, 0x7d9a6d);
    grid.position.set(cx, -h - 0.001, cz);
    scene.add(grid);
  })();

  // ---------------------------------------------------------------- per-frame update
  const X_B = new THREE.Vector3(1, 0, 0);

  /** Pose every episode's bodies and arrows at time t; returns each one's sample index. */
  function updateBodies(t) {
    return episodes.map(function (ep) {
      const i = indexAt(ep.ch.t, t), ch = ep.ch;
      const pU = vec3(ch.uav_pos_f, i), qU = quat(ch.uav_quat, i);
      ep.uav.position.copy(pU);
      ep.uav.quaternion.copy(qU);
      ep.cart.position.copy(vec3(ch.cart_pos_f, i));
      ep.cart.quaternion.copy(quat(ch.cart_quat, i));
      const v = vec3(ch.uav_vel_f, i), speed = v.length();
      ep.arrows.vel.visible = speed > 1e-6;
      if (ep.arrows.vel.visible) setArrow(ep.arrows.vel, pU, v.clone().divideScalar(speed), VEL_SCALE * speed);
      setArrow(ep.arrows.bodyX, pU, X_B.clone().applyQuaternion(qU), BODY_X_LEN);
      const F = vec3(ch.reaction_force_f, i), fn = F.length();
      ep.reactionShown = ch.phase[i] === 2 && fn > 0;  // while captured, and non-zero
      ep.arrows.reaction.visible = ep.reactionShown;
      if (ep.reactionShown) {
        const contact = new THREE.Vector3().fromArray(ep.scene.uav.contact_b).applyQuaternion(qU).add(pU);
        setArrow(ep.arrows.reaction, contact, F.divideScalar(fn), 0.5 * Math.log10(1 + fn / 2));
      }
      const h = ep.scene.track.rail_height_m, alt = Math.max(0, h - pU.z);
      ep.shadow.position.set(pU.x, pU.y, h - 0.003);
      ep.shadow.material.opacity = 0.32 * Math.max(0.15, 1 - alt / 40);
      // from above its own nose the followed UAV's arrows and label only block the view
      const own = view.camera === "nose" && ep.index === view.episode;
      ep.arrows.vel.visible = ep.arrows.vel.visible && !own;
      ep.arrows.bodyX.visible = !own;
      ep.arrows.reaction.visible = ep.arrows.reaction.visible && !own;
      if (ep.tag) {
        ep.tag.position.set(pU.x, pU.y, pU.z - 0.45);
        ep.tag.visible = !own;
      }
      return i;
    });
  }

  /** Eye, target and up (f coordinates, lanes included) of a camera preset now. */
  function cameraPose(id, ep, i) {
    const lane = new THREE.Vector3(0, ep.laneY, 0);
    const pU = vec3(ep.ch.uav_pos_f, i).add(lane), pC = vec3(ep.ch.cart_pos_f, i).add(lane);
    const up = new THREE.Vector3(0, 0, -1);
    const tr = ep.scene.track;
    switch (id) {
      case "start": {  // a spectator standing beside the start of the track, watching the UAV
        const x0 = tr.usable_m ? tr.usable_m[0] : 0;
        return { eye: new THREE.Vector3(x0 - 3, ep.laneY - 5, -1.7), target: pU, up: up };
      }
      case "uav":  // chase camera behind, left of and above the UAV (not rolling with it)
        return { eye: pU.clone().add(new THREE.Vector3(-5, -1.5, -1.2)), target: pU, up: up };
      case "cart":  // beside the cart, slightly behind it
        return { eye: pC.clone().add(new THREE.Vector3(-0.6, -2.4, -0.7)), target: pC, up: up };
      case "track": {  // travels with the cart, 6 m behind it, looking along the track
        const eye = new THREE.Vector3(pC.x - 6, ep.laneY, -1.2);
        return { eye: eye, target: eye.clone().add(new THREE.Vector3(1, 0, 0.08)), up: up };
      }
      case "nose": {  // 0.12 m above the fuselage part's front face, looking forward along
        // the body x axis, rolling with it
        const q = quat(ep.ch.uav_quat, i);
        const fus = ep.scene.parts.find(function (p) { return p.name === "fuselage"; });
        const eye = new THREE.Vector3(fus.max_m[0], 0, fus.min_m[2] - 0.12).applyQuaternion(q).add(pU);
        const a = 6 / DEG;  // looking 6 deg below the body axis
        const dir = new THREE.Vector3(Math.cos(a), 0, Math.sin(a)).applyQuaternion(q);
        return { eye: eye, target: eye.clone().add(dir.multiplyScalar(10)),
          up: new THREE.Vector3(0, 0, -1).applyQuaternion(q) };
      }
      default:  // "orbit": the starting view when it is chosen
        return { eye: pU.clone().add(new THREE.Vector3(-6, -6, -4)), target: pU, up: up };
    }
  }

  let orbitFollow = null;  // the followed UAV's world position the orbit camera last saw
  function updateCamera(indices, reset) {
    const ep = episodes[view.episode], i = indices[view.episode];
    const pose = cameraPose(view.camera, ep, i);
    const eye = fToWorld(pose.eye), target = fToWorld(pose.target), up = fToWorld(pose.up);
    const xr = renderer && renderer.xr.isPresenting;
    if (view.camera === "orbit" && controls) {
      if (reset || !orbitFollow) {
        camera.position.copy(eye);
        camera.up.set(0, 1, 0);
        controls.target.copy(target);
      } else {  // follow the UAV's motion; the user's rotation, zoom and pan are kept
        const d = target.clone().sub(orbitFollow);
        camera.position.add(d);
        controls.target.add(d);
      }
      orbitFollow = target.clone();
      controls.enabled = !xr;
      controls.update();
      return;
    }
    if (controls) controls.enabled = false;
    orbitFollow = null;
    if (xr) {
      // the headset drives the camera inside the rig: move the rig (yaw only, for comfort)
      const dir = target.clone().sub(eye);
      rig.position.set(eye.x, eye.y - EYE_HEIGHT, eye.z);
      rig.rotation.set(0, Math.atan2(-dir.x, -dir.z), 0);
      return;
    }
    camera.position.copy(eye);
    camera.up.copy(up);
    camera.lookAt(target);
  }

  // ---------------------------------------------------------------- panel
  const $ = function (id) { return document.getElementById(id); };
  function setText(id, text) {
    const el = $(id);
    if (el.textContent !== text) el.textContent = text;
  }

  function updatePanel(indices) {
    const ep = episodes[view.episode], i = indices[view.episode], ch = ep.ch;
    setText("val-time", view.t.toFixed(3));
    setText("val-sample_time", ch.t[i].toFixed(3));
    setText("val-phase", String(ch.phase[i]));
    setText("val-phase_name", PHASES[ch.phase[i]] || "");
    setText("val-uav_height_m", ch.uav_height_m[i].toFixed(3));
    setText("val-uav_speed_mps", ch.uav_speed_mps[i].toFixed(3));
    setText("val-uav_pitch_deg", (ch.uav_pitch_rad[i] * 180 / Math.PI).toFixed(2));
    setText("val-alpha_deg", (ch.alpha_rad[i] * 180 / Math.PI).toFixed(2));
    setText("val-cart_gap_mm", (ch.cart_gap_m[i] * 1000).toFixed(2));
    setText("val-cart_pitch_deg", (ch.cart_pitch_rad[i] * 180 / Math.PI).toFixed(3));
    setText("val-cart_speed_mps", ch.cart_speed_mps[i].toFixed(3));
    setText("val-reaction_N", ep.reaction[i].toFixed(1));
    setText("val-uav_tilt_deg", (tilt(ch, i) * 180 / Math.PI).toFixed(2));
    setText("clock", view.t.toFixed(3) + " / " + duration.toFixed(3) + " s");
    const scrub = $("scrub");
    if (Number(scrub.value) !== view.t) scrub.value = String(view.t);
    setText("btn-play", view.playing ? "\u25AE\u25AE pause" : "\u25B6 play");
  }

  /** The angle between the UAV's and the cart's z axes at sample i (0: level on it). */
  function tilt(ch, i) {
    const zb = quatZ(ch.uav_quat, i), zs = quatZ(ch.cart_quat, i);
    const c = zb[0] * zs[0] + zb[1] * zs[1] + zb[2] * zs[2];
    return Math.acos(Math.max(-1, Math.min(1, c)));
  }
  /** The body z axis in f of the quaternion (w, x, y, z) at sample i. */
  function quatZ(q, i) {
    const w = q[4 * i], x = q[4 * i + 1], y = q[4 * i + 2], z = q[4 * i + 3];
    return [2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)];
  }

  function describe(ep) {
    const m = ep.meta, ev = m.events || {}, parts = [];
    for (const k of ["source", "policy", "scenario", "seed", "params"]) {
      if (m[k] !== undefined && m[k] !== null) parts.push(k + ": " + m[k]);
    }
    if (m.sample_period_s) parts.push("sample period: " + m.sample_period_s.toFixed(4) + " s");
    parts.push("samples: " + ep.n + ", duration " + ep.duration.toFixed(3) + " s");
    const evNames = { liftoff_time_s: "lift-off at %s s", touchdown_time_s: "touchdown at %s s",
      miss_time_s: "miss at %s s", latch_time_s: "latched at %s s",
      unlatch_time_s: "the latch let go at %s s", box_contact_time_s: "box strike at %s s",
      crash_time_s: "CRASHED on the ground at %s s",
      peak_reaction_force_N: "peak reaction force %s N", peak_box_force_N: "peak box force %s N" };
    for (const k in evNames) {
      if (typeof ev[k] === "number") parts.push(evNames[k].replace("%s", ev[k].toFixed(k.endsWith("_N") ? 1 : 3)));
    }
    return parts.join(" \u00b7 ");
  }

  // ---------------------------------------------------------------- plots
  // Four strips of the selected episode (other episodes in grey behind): height, speed,
  // pitch and angle of attack, |reaction force| on a log axis; a cursor at the current time.
  const plotCanvas = $("plots");
  const plotStatic = document.createElement("canvas");  // drawn once per episode / size
  const STRIPS = [
    { title: "UAV height [m]", series: [function (ep) { return ep.ch.uav_height_m; }] },
    { title: "UAV speed [m/s]", series: [function (ep) { return ep.ch.uav_speed_mps; }] },
    { title: "pitch (solid), angle of attack (dashed) [deg]", deg: true,
      series: [function (ep) { return ep.ch.uav_pitch_rad; }, function (ep) { return ep.ch.alpha_rad; }] },
    { title: "reaction force [N], log axis", log: true, series: [function (ep) { return ep.reaction; }] },
  ];
  const PLOT_LEFT = 40, PLOT_RIGHT = 6;

  function plotValue(strip, v) {
    if (strip.deg) return v * DEG;
    if (strip.log) return Math.log10(1 + Math.max(0, v));
    return v;
  }

  function drawPlotsStatic() {
    const dpr = window.devicePixelRatio || 1;
    const w = Math.max(50, plotCanvas.clientWidth), h = Math.max(50, plotCanvas.clientHeight);
    for (const c of [plotCanvas, plotStatic]) { c.width = Math.round(w * dpr); c.height = Math.round(h * dpr); }
    const g = canvas2d(plotStatic);
    g.setTransform(dpr, 0, 0, dpr, 0, 0);
    g.clearRect(0, 0, w, h);
    const sh = h / STRIPS.length, x0 = PLOT_LEFT, x1 = w - PLOT_RIGHT;
    const tx = function (t) { return x0 + (x1 - x0) * (duration > 0 ? t / duration : 0); };
    g.font = "10px system-ui, sans-serif";
    STRIPS.forEach(function (strip, s) {
      const top = s * sh + 13, bottom = (s + 1) * sh - 4;
      let lo = Infinity, hi = -Infinity;
      for (const ep of episodes) for (const get of strip.series) {
        const a = get(ep);
        for (let i = 0; i < ep.n; i++) {
          const v = plotValue(strip, a[i]);
          if (Number.isFinite(v)) { if (v < lo) lo = v; if (v > hi) hi = v; }
        }
      }
      if (!Number.isFinite(lo)) { lo = 0; hi = 1; }
      if (strip.log) { lo = 0; hi = Math.max(hi, 1); }
      if (hi - lo < 1e-9) { lo -= 0.5; hi += 0.5; }
      const pad = 0.06 * (hi - lo);
      lo -= strip.log ? 0 : pad; hi += pad;
      const ty = function (v) { return bottom - (bottom - top) * (v - lo) / (hi - lo); };
      g.fillStyle = "#f6f8fa";
      g.fillRect(x0, top, x1 - x0, bottom - top);
      g.fillStyle = "#5f6b76";
      g.fillText(strip.title, x0, top - 3);
      // y ticks: min / max, or the decades of the log axis
      g.strokeStyle = "#dde3e8";
      g.lineWidth = 1;
      const ticks = strip.log
        ? [0, 1, 2, 3, 4].filter(function (d) { return d <= hi; }).map(function (d) {
          return [Math.log10(1 + (d === 0 ? 0 : Math.pow(10, d))), d === 0 ? "0" : String(Math.pow(10, d))];
        })
        : [[lo + pad, (lo + pad).toFixed(2)], [hi - pad, (hi - pad).toFixed(2)]];
      for (const tk of ticks) {
        const y = ty(tk[0]);
        g.beginPath(); g.moveTo(x0, y); g.lineTo(x1, y); g.stroke();
        g.fillText(tk[1], 2, y + 3);
      }
      // other episodes grey, the selected one in its colour on top
      const order = episodes.filter(function (e) { return e.index !== view.episode; })
        .concat([episodes[view.episode]]);
      for (const ep of order) {
        strip.series.forEach(function (get, k) {
          const a = get(ep);
          g.strokeStyle = ep.index === view.episode ? ep.color : "#b5bcc3";
          g.lineWidth = ep.index === view.episode ? 1.5 : 1;
          g.setLineDash(k === 1 ? [4, 3] : []);
          g.beginPath();
          let pen = false;
          for (let i = 0; i < ep.n; i++) {
            const v = plotValue(strip, a[i]);
            if (!Number.isFinite(v)) { pen = false; continue; }
            const x = tx(ep.ch.t[i]), y = ty(v);
            if (pen) g.lineTo(x, y); else { g.moveTo(x, y); pen = true; }
          }
          g.stroke();
        });
      }
      g.setLineDash([]);
    });
    g.fillStyle = "#5f6b76";
    g.fillText("0", x0, h - 1);
    const end = duration.toFixed(1) + " s";
    g.fillText(end, x1 - g.measureText(end).width, h - 1);
  }

  function drawPlots() {
    const g = canvas2d(plotCanvas);
    const dpr = window.devicePixelRatio || 1;
    g.setTransform(1, 0, 0, 1, 0, 0);
    g.clearRect(0, 0, plotCanvas.width, plotCanvas.height);
    g.drawImage(plotStatic, 0, 0);
    const w = plotCanvas.width / dpr, x0 = PLOT_LEFT, x1 = w - PLOT_RIGHT;
    const x = x0 + (x1 - x0) * (duration > 0 ? view.t / duration : 0);
    g.setTransform(dpr, 0, 0, dpr, 0, 0);
    g.strokeStyle = "#111";
    g.lineWidth = 1;
    g.beginPath(); g.moveTo(x, 0); g.lineTo(x, plotCanvas.height / dpr); g.stroke();
  }

  // ---------------------------------------------------------------- refresh and loop
  let indices = episodes.map(function () { return 0; });
  let resetCamera = true;

  /** Bring scene, camera, panel and plots to the current state (no rendering). */
  function refresh() {
    indices = updateBodies(view.t);
    updateCamera(indices, resetCamera);
    resetCamera = false;
    updatePanel(indices);
    drawPlots();
    view.dirty = true;
  }

  function renderNow() {
    if (!renderer) return;
    renderer.render(scene, camera);
    view.frames += 1;
    view.dirty = false;
  }

  function onFrame(now) {
    const last = view.lastNow;
    view.lastNow = now;
    if (view.playing && last !== null) {
      const dt = Math.min(0.5, Math.max(0, (now - last) / 1000));  // no jump after a stall
      view.t = Math.min(duration, view.t + dt * view.speed);
      if (view.t >= duration) view.playing = false;
      refresh();
    } else if (view.camera === "orbit" || (renderer && renderer.xr.isPresenting)) {
      updateCamera(indices, false);
    }
    if (view.dirty || (renderer && renderer.xr.isPresenting)) renderNow();
  }

  function resize() {
    const w = Math.max(1, stage.clientWidth), h = Math.max(1, canvas.clientHeight);
    if (renderer && !renderer.xr.isPresenting) renderer.setSize(w, h, false);
    camera.aspect = w / h;
    camera.updateProjectionMatrix();
    drawPlotsStatic();
    drawPlots();
    view.dirty = true;
  }

  // ---------------------------------------------------------------- the public functions
  function play() {
    if (view.t >= duration) view.t = 0;
    view.playing = true;
    view.lastNow = null;
    refresh();
  }
  function pause() { view.playing = false; refresh(); }
  function toggle() { if (view.playing) pause(); else play(); }
  function seek(t) {
    const v = Number(t);
    if (!Number.isFinite(v)) throw new Error("seek(" + t + "): not a number");
    view.t = Math.min(Math.max(v, 0), duration);
    refresh();
  }
  function rewind() { view.playing = false; seek(0); }
  function step(n) {  // n samples of the selected episode forward (or back)
    const ep = episodes[view.episode];
    const i = Math.min(Math.max(indexAt(ep.ch.t, view.t) + n, 0), ep.n - 1);
    view.playing = false;
    seek(ep.ch.t[i]);
  }
  function setSpeed(x) {
    const v = Number(x);
    if (!(v > 0)) throw new Error("setSpeed(" + x + "): must be > 0");
    view.speed = v;
    const sel = $("speed");
    if (Array.prototype.some.call(sel.options, function (o) { return Number(o.value) === v; })) sel.value = String(v);
  }
  function setCamera(id) {
    if (!CAMERAS.some(function (c) { return c.id === id; })) {
      throw new Error("setCamera(" + id + "): one of " + CAMERAS.map(function (c) { return c.id; }).join(", "));
    }
    view.camera = id;
    resetCamera = true;
    document.querySelectorAll("#cameras button").forEach(function (b) {
      b.classList.toggle("active", b.dataset.camera === id);
    });
    refresh();
  }
  function setEpisode(k) {
    const v = Number(k);
    if (!(Number.isInteger(v) && v >= 0 && v < episodes.length)) {
      throw new Error("setEpisode(" + k + "): 0 to " + (episodes.length - 1));
    }
    view.episode = v;
    $("episode").value = String(v);
    $("info").textContent = describe(episodes[v]);
    resetCamera = true;
    drawPlotsStatic();
    refresh();
  }

  function names(group, kind) {
    return group.children.filter(function (m) { return m[kind]; }).map(function (m) { return m.name; });
  }
  function state() {
    const p = new THREE.Vector3(), d = new THREE.Vector3();
    camera.getWorldPosition(p);
    camera.getWorldDirection(d);
    return {
      ready: view.ready, error: view.error, t: view.t, duration: duration,
      playing: view.playing, speed: view.speed, camera: view.camera, episode: view.episode,
      episodes: episodes.length, index: indices[view.episode], indices: indices.slice(),
      sampleTime: episodes[view.episode].ch.t[indices[view.episode]],
      cameraPosition: p.toArray(), cameraDirection: d.toArray(), frames: view.frames,
      reactionArrow: !!episodes[view.episode].reactionShown,
      parts: episodes.map(function (e) {  // the part meshes drawn, per episode and body
        return { cart: names(e.cart, "isMesh"), uav: names(e.uav, "isMesh"), track: names(e.track, "isMesh") };
      }),
      labels: episodes.map(function (e) { return names(e.track, "isSprite"); }),  // the posts' texts
      vr: view.vr, webgl2: !!(renderer && renderer.capabilities.isWebGL2),
    };
  }

  // ---------------------------------------------------------------- UI wiring
  const speedSel = $("speed");
  for (const s of SPEEDS) {
    const o = document.createElement("option");
    o.value = String(s);
    o.textContent = s + "x";
    speedSel.appendChild(o);
  }
  speedSel.value = "1";
  speedSel.addEventListener("change", function () { setSpeed(speedSel.value); });
  $("btn-play").addEventListener("click", toggle);
  $("btn-rewind").addEventListener("click", rewind);
  const scrub = $("scrub");
  scrub.max = String(duration);
  scrub.addEventListener("input", function () {  // scrubbing pauses the playback
    view.playing = false;
    let v = parseFloat(scrub.value);
    // the bar's end is the last sample: the browser may round a value at its maximum
    if (v >= duration - 1e-9 * Math.max(1, duration)) v = duration;
    seek(v);
  });
  const camBox = $("cameras");
  CAMERAS.forEach(function (c, k) {
    const b = document.createElement("button");
    b.textContent = (k + 1) + " " + c.label;
    b.dataset.camera = c.id;
    b.id = "cam-" + c.id;
    b.addEventListener("click", function () { setCamera(c.id); });
    camBox.appendChild(b);
  });
  const epSel = $("episode");
  episodes.forEach(function (ep, k) {
    const o = document.createElement("option");
    o.value = String(k);
    o.textContent = ep.label;
    o.style.color = ep.color;
    epSel.appendChild(o);
  });
  epSel.addEventListener("change", function () { setEpisode(epSel.value); });
  document.addEventListener("keydown", function (e) {
    const tag = e.target && e.target.tagName;
    if (tag === "INPUT" || tag === "SELECT" || (tag === "BUTTON" && e.key === " ")) return;
    if (e.key === " ") { toggle(); e.preventDefault(); }
    else if (e.key === "Home") rewind();
    else if (e.key === "ArrowRight") step(1);
    else if (e.key === "ArrowLeft") step(-1);
    else if (e.key >= "1" && e.key <= String(CAMERAS.length)) setCamera(CAMERAS[Number(e.key) - 1].id);
  });

  // WebXR: the "Enter VR" button only where the browser offers immersive VR
  function setupVR() {
    const note = $("vr-note");
    if (!renderer) { view.vr = "unavailable"; return; }
    renderer.xr.enabled = true;
    const unsupported = function (state, text) { view.vr = state; note.textContent = text; };
    if (!navigator.xr || !window.isSecureContext) {
      unsupported("unavailable", "VR: WebXR is not offered by this browser");
      return;
    }
    navigator.xr.isSessionSupported("immersive-vr").then(function (ok) {
      if (!ok) { unsupported("unsupported", "VR: no immersive-vr device"); return; }
      const b = THREE.VRButton.createButton(renderer);
      b.id = "btn-vr";
      $("vr-slot").appendChild(b);
      view.vr = "supported";
      note.textContent = "";
    }, function () { unsupported("unsupported", "VR: not allowed here"); });
    renderer.xr.addEventListener("sessionstart", function () { resetCamera = true; refresh(); });
    renderer.xr.addEventListener("sessionend", function () {
      rig.position.set(0, 0, 0);
      rig.rotation.set(0, 0, 0);
      resetCamera = true;
      resize();
      refresh();
    });
  }

  window.maglaunchViewer = {
    play: play, pause: pause, toggle: toggle, rewind: rewind, seek: seek, step: step,
    setSpeed: setSpeed, setCamera: setCamera, setEpisode: setEpisode, state: state,
    render: renderNow,
    cameras: CAMERAS.map(function (c) { return c.id; }),
    cameraLabels: CAMERAS.reduce(function (o, c) { o[c.id] = c.label; return o; }, {}),
    speeds: SPEEDS.slice(),
    episodes: episodes.map(function (e) { return e.label; }),
    duration: duration,
  };

  setupVR();
  setEpisode(0);
  setCamera(view.camera);
  if (typeof ResizeObserver === "function") new ResizeObserver(resize).observe(stage);
  window.addEventListener("resize", resize);
  resize();
  refresh();
  renderNow();
  view.ready = true;
  if (renderer) renderer.setAnimationLoop(onFrame);
})();
