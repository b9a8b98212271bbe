/* gtctlc comparison player, loaded after Meshcat's viewer (main.min.js).
 *
 * A page calls GTCTLC_PLAYER.start(spec) (spec: see gtctlc/viz/scene.py). The player
 *   1. takes the page's geometries from window.GTCTLC_LIB (filled by the shared
 *      assets/geometry-*.js script, or inline in a standalone page),
 *   2. builds ONE three.js JSON object (a group per arm, a node per visual geometry, a
 *      mesh under each node) in which every geometry is listed once and referenced by
 *      uuid from every arm, and hands it to Meshcat as a plain `set_object` command, so
 *      Meshcat's own loaders parse the .dae/.stl/.obj files, each once,
 *   3. sends one `set_animation` command: one clip whose tracks are views into the
 *      page's keyframe blob,
 *   4. frames the camera on the animation's bounding box, and adds the legend, labels
 *      that follow the arms, and a control bar driving Meshcat's animator.
 * window.gtctlc exposes {ready, error, play, pause, seek, time, duration, playing,
 * setLoop, frame, timings} for tests. Nothing is fetched: data arrives as scripts.
 */
(function () {
  "use strict";

  const TYPED = {
    Uint8Array: Uint8Array, Uint16Array: Uint16Array, Uint32Array: Uint32Array,
    Float32Array: Float32Array,
  };
  const ICON_PLAY = '<svg viewBox="0 0 14 14"><path d="M2 1 L13 7 L2 13 Z" fill="#111"/></svg>';
  const ICON_PAUSE = '<svg viewBox="0 0 14 14"><rect x="2" y="1" width="3.5" height="12" ' +
    'fill="#111"/><rect x="8.5" y="1" width="3.5" height="12" fill="#111"/></svg>';

  function b64bytes(s) {
    const bin = atob(s);
    const out = new Uint8Array(bin.length);
    for (let i = 0; i < bin.length; i++) out[i] = bin.charCodeAt(i);
    return out;
  }

  // {"$typed": "Float32Array", "b64": ...} -> a typed array, recursively.
  function revive(x) {
    if (Array.isArray(x)) return x.map(revive);
    if (x === null || typeof x !== "object") return x;
    if (x.$typed !== undefined) return new TYPED[x.$typed](b64bytes(x.b64).buffer);
    const out = {};
    for (const k of Object.keys(x)) out[k] = revive(x[k]);
    return out;
  }

  function el(tag, attrs, parent) {
    const e = document.createElement(tag);
    for (const [k, v] of Object.entries(attrs || {})) {
      if (k === "text") e.textContent = v;
      else if (k === "style") e.style.cssText = v;
      else e.setAttribute(k, v);
    }
    if (parent) parent.appendChild(e);
    return e;
  }

  function fail(msg) {
    const box = document.getElementById("gtctlc-error") ||
      el("div", {id: "gtctlc-error"}, document.body);
    box.textContent = "gtctlc animation: " + msg;
    window.gtctlc = Object.assign(window.gtctlc || {}, {error: msg});
    console.error("gtctlc animation:", msg);
  }

  function geometries(spec) {
    const lib = window.GTCTLC_LIB || {};
    return spec.geometries.map(([libId, uuid]) => {
      const g = lib[libId] && lib[libId][uuid];
      if (g === undefined) throw new Error(`geometry ${uuid} missing: ${libId}.js did not load`);
      return revive(g);
    });
  }

  // One set_object: arms a<i> -> nodes a<i>g<j> (animated) -> meshes (static matrix).
  function buildScene(viewer, spec, THREE) {
    const uuid = () => THREE.MathUtils.generateUUID();
    const I = [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1];
    const arms = spec.arms.map((arm, i) => ({
      uuid: uuid(), type: "Group", name: `a${i}`,
      matrix: [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, ...arm.offset, 1],
      children: arm.links.map((lk, j) => ({
        uuid: uuid(), type: "Object3D", name: `a${i}g${j}`, matrix: lk.pose0,
        children: [{uuid: uuid(), type: "Mesh", name: `a${i}g${j}m`, geometry: lk.geometry,
                    material: lk.material, matrix: lk.matrix}],
      })),
    }));
    viewer.handle_command({
      type: "set_object", path: "/gtctlc",
      object: {metadata: {version: 4.5, type: "Object"}, geometries: geometries(spec),
               materials: spec.materials,
               object: {uuid: uuid(), type: "Group", name: "gtctlc", matrix: I, children: arms}},
    });
    return viewer.scene_tree.find(["gtctlc", "<object>"]).object;
  }

  // One clip; its tracks are Float32Array views into the keyframe blob. Times are in
  // seconds with clip fps = 1: AnimationClip.parse scales every track's times by 1/fps
  // in place, so with fps != 1 the one shared times array would be scaled once per track.
  function buildAnimation(viewer, spec) {
    const F = spec.n_frames;
    const blob = new Float32Array(b64bytes(spec.keys).buffer);
    const times = new Float32Array(F);
    for (let k = 0; k < F; k++) times[k] = k / spec.fps;
    const tracks = [];
    spec.arms.forEach((arm, i) => arm.links.forEach((lk, j) => {
      if (lk.track === null) return;
      const base = lk.track * F * 7;  // per track: F positions (xyz), then F quaternions
      tracks.push({name: `a${i}g${j}.position`, type: "vector3", times: times,
                   values: blob.subarray(base, base + 3 * F)});
      tracks.push({name: `a${i}g${j}.quaternion`, type: "quaternion", times: times,
                   values: blob.subarray(base + 3 * F, base + 7 * F)});
    }));
    if (!tracks.length) return 0;
    viewer.handle_command({
      type: "set_animation", path: "",
      animations: [{path: "/gtctlc/<object>", clip: {name: "default", fps: 1, tracks}}],
      // Always start playing: Animator.seek shows nothing before the actions are active.
      options: {play: true, repetitions: spec.loop ? Infinity : 1, clampWhenFinished: true},
    });
    return viewer.animator.duration;
  }

  // The camera on the animation's box, from spec.camera.view, with room for the bar.
  function cameraFitter(viewer, spec, THREE, bar) {
    const toThree = (p) => new THREE.Vector3(p[0], p[2], -p[1]);  // z-up world -> y-up
    const [lo, hi] = spec.camera.bbox;
    return function frameCamera() {
      const cam = viewer.camera;
      viewer.set_3d_pane_size();
      cam.fov = spec.camera.fov;
      const c = toThree([(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, (lo[2] + hi[2]) / 2]);
      const back = toThree(spec.camera.view).normalize();
      const right = new THREE.Vector3(0, 1, 0).cross(back).normalize();
      const up = back.clone().cross(right);
      const h = window.innerHeight, w = viewer.dom_element.offsetWidth || window.innerWidth;
      const usable = Math.max(0.5, 1 - (bar.offsetHeight + 8) / h);
      const tanV = Math.tan(THREE.MathUtils.degToRad(cam.fov) / 2);
      const tv = tanV * usable, th = tanV * (w / h);
      let D = 0;
      for (const x of [lo[0], hi[0]]) for (const y of [lo[1], hi[1]]) for (const z of [lo[2], hi[2]]) {
        const p = toThree([x, y, z]).sub(c);
        D = Math.max(D, p.dot(back) + Math.abs(p.dot(right)) / th,
                     p.dot(back) + Math.abs(p.dot(up)) / tv);
      }
      D = Math.max(D, 1e-3) * spec.camera.margin;
      // Lower the target by half the bar, so that the box sits in the free area.
      const target = c.clone().add(up.clone().multiplyScalar(-(1 - usable) * D * tanV));
      cam.position.copy(target.clone().add(back.clone().multiplyScalar(D)));
      cam.near = Math.max(1e-3, D / 100);
      cam.far = D * 100;
      cam.updateProjectionMatrix();
      viewer.controls.target.copy(target);
      viewer.controls.update();
      viewer.set_dirty();
    };
  }

  function buildLegend(spec, root, viewer) {
    const legend = el("div", {id: "gtctlc-legend"}, document.body);
    el("h1", {text: spec.title}, legend);
    if (spec.subtitle) el("div", {class: "sub", text: spec.subtitle}, legend);
    for (const entry of spec.legend) {
      const row = el("label", {}, legend);
      const box = el("input", {type: "checkbox"}, row);
      box.checked = true;
      box.addEventListener("change", () => {
        for (const i of entry.arms) root.getObjectByName(`a${i}`).visible = box.checked;
        viewer.set_dirty();
      });
      el("span", {class: "sw", style: `background:${entry.color};opacity:${
        Math.max(entry.opacity, 0.45)}`}, row);
      el("span", {text: entry.label}, row);
      if (entry.note) el("span", {class: "note", text: entry.note}, row);
    }
  }

  // HTML labels placed every frame by projecting a point (or a node) with the camera.
  function tagPlacer(spec, root, viewer, THREE) {
    const tags = spec.tags.map((tag) => {
      const div = el("div", {class: "gtctlc-tag" + (tag.reference ? " ref" : ""),
                             text: tag.text}, document.body);
      if (!tag.reference) div.style.background = tag.color;
      return {tag, div, node: tag.node ? root.getObjectByName(tag.node) : null};
    });
    const v = new THREE.Vector3();
    return function placeTags() {
      const cam = viewer.camera;
      cam.updateMatrixWorld();
      root.updateMatrixWorld();
      const canvas = viewer.renderer.domElement;
      for (const {tag, div, node} of tags) {
        if (node) node.getWorldPosition(v); else v.set(tag.at[0], tag.at[2], -tag.at[1]);
        v.project(cam);
        const on = root.getObjectByName(`a${tag.arm}`).visible && v.z < 1 &&
          Math.abs(v.x) <= 1.05 && Math.abs(v.y) <= 1.05;
        const place = on ? `${((v.x + 1) / 2) * canvas.clientWidth}px ${
          ((1 - v.y) / 2) * canvas.clientHeight}px` : "none";
        if (div.dataset.place === place) continue;  // unchanged: nothing to lay out again
        div.dataset.place = place;
        div.style.display = on ? "" : "none";
        if (on) [div.style.left, div.style.top] = place.split(" ");
      }
    };
  }

  function buildBar(duration, fps) {
    const bar = el("div", {id: "gtctlc-bar"}, document.body);
    const ui = {bar};
    ui.play = el("button", {id: "gtctlc-play", title: "play / pause (space)"}, bar);
    ui.slider = el("input", {id: "gtctlc-slider", type: "range", min: "0",
                             max: String(duration), step: String(1 / fps), value: "0"}, bar);
    ui.readout = el("span", {id: "gtctlc-time"}, bar);
    const loopLabel = el("label", {title: "repeat forever"}, bar);
    ui.loop = el("input", {id: "gtctlc-loop", type: "checkbox"}, loopLabel);
    loopLabel.appendChild(document.createTextNode(" loop"));
    ui.speed = el("select", {id: "gtctlc-speed", title: "playback speed"}, bar);
    for (const s of [0.1, 0.25, 0.5, 1, 2]) {
      const o = el("option", {value: String(s), text: `${s}×`}, ui.speed);
      if (s === 1) o.selected = true;
    }
    ui.view = el("button", {id: "gtctlc-view", title: "frame the arms again",
                            text: "fit view"}, bar);
    return ui;
  }

  // The control bar's behaviour: only Animator's own calls (play, pause, seek, actions).
  function controls(viewer, ui, duration, THREE) {
    const animator = viewer.animator;
    const state = {scrubbing: false, wasPlaying: false};
    const time = () => (animator.actions.length ? animator.actions[0].time : 0);
    // Called every frame: the page is written only where it changes, so that a paused
    // page is not laid out and painted again 60 times a second.
    let shown = {icon: null, t: null, scrubbing: null};
    const show = () => {
      const icon = animator.playing ? ICON_PAUSE : ICON_PLAY, t = time();
      if (icon === shown.icon && t === shown.t && state.scrubbing === shown.scrubbing) return;
      if (ui.play.innerHTML !== icon) ui.play.innerHTML = icon;
      if (!state.scrubbing) ui.slider.value = String(t);
      ui.readout.textContent = `t = ${t.toFixed(2)} s / ${duration.toFixed(2)} s`;
      shown = {icon, t, scrubbing: state.scrubbing};
    };
    const seek = (t) => {
      if (!animator.actions.length) return;
      animator.seek(Math.max(0, Math.min(duration, t)));
      animator.display_progress(time());
      show();
    };
    const play = () => {
      if (!animator.actions.length) return;
      if (time() >= duration - 1e-6) seek(0);  // at the end of a play that did not loop
      animator.play();
      show();
    };
    const pause = () => { animator.pause(); show(); };
    const setLoop = (on) => {
      for (const a of animator.actions) a.setLoop(on ? THREE.LoopRepeat : THREE.LoopOnce,
                                                   on ? Infinity : 1);
      ui.loop.checked = on;
    };
    ui.play.addEventListener("click", () => (animator.playing ? pause() : play()));
    ui.slider.addEventListener("pointerdown", () => {
      state.scrubbing = true; state.wasPlaying = animator.playing; animator.pause();
    });
    ui.slider.addEventListener("input", () => {
      if (!state.scrubbing) { state.wasPlaying = animator.playing; animator.pause(); }
      seek(parseFloat(ui.slider.value));
    });
    ui.slider.addEventListener("change", () => {
      state.scrubbing = false; seek(parseFloat(ui.slider.value));
      if (state.wasPlaying) play();
    });
    ui.loop.addEventListener("change", () => setLoop(ui.loop.checked));
    ui.speed.addEventListener("change", () => {
      animator.mixer.timeScale = parseFloat(ui.speed.value);
    });
    window.addEventListener("keydown", (e) => {
      if (e.code === "Space" && !["INPUT", "SELECT"].includes(e.target.tagName)) {
        e.preventDefault(); ui.play.click();
      }
    });
    return {time, show, seek, play, pause, setLoop, state};
  }

  async function run(spec) {
    if (typeof MeshCat === "undefined") {
      throw new Error("Meshcat's viewer script did not load (keep the assets/ folder next " +
                      "to this file)");
    }
    const THREE = MeshCat.THREE;
    const t0 = performance.now();
    const viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
    window.viewer = viewer;  // as Meshcat's own pages do
    const root = buildScene(viewer, spec, THREE);
    const tScene = performance.now();
    const duration = buildAnimation(viewer, spec);
    viewer.set_property(["Axes"], "visible", false);  // Meshcat's axes sit inside the arms
    buildLegend(spec, root, viewer);
    const placeTags = tagPlacer(spec, root, viewer, THREE);
    const ui = buildBar(duration, spec.fps);
    const ctl = controls(viewer, ui, duration, THREE);
    ctl.setLoop(spec.loop);
    if (!spec.autoplay) { ctl.pause(); ctl.seek(0); }
    const frameCamera = cameraFitter(viewer, spec, THREE, ui.bar);
    let userMoved = false;
    viewer.controls.addEventListener("start", () => { userMoved = true; });
    ui.view.addEventListener("click", () => { userMoved = false; frameCamera(); });
    window.addEventListener("resize", () => { if (!userMoved) frameCamera(); });
    // A play that does not loop ends with Animator pausing and resetting the time to 0
    // without posing the arms again: show the last frame instead.
    let lastPlaying = viewer.animator.playing;
    function tick() {
      requestAnimationFrame(tick);
      const animator = viewer.animator;
      if (lastPlaying && !animator.playing && !ctl.state.scrubbing && !ui.loop.checked &&
          ctl.time() === 0) ctl.seek(duration);
      lastPlaying = animator.playing;
      ctl.show();
      placeTags();
    }
    frameCamera();
    ctl.show();
    requestAnimationFrame(tick);
    await new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r)));
    window.gtctlc = Object.assign(window.gtctlc || {}, {
      ready: true, play: ctl.play, pause: ctl.pause, seek: ctl.seek, time: ctl.time,
      duration, setLoop: ctl.setLoop, frame: frameCamera,
      playing: () => viewer.animator.playing,
      timings: {scene: tScene - t0, total: performance.now() - t0},
    });
  }

  async function start(spec) {
    try {
      await run(spec);
    } catch (e) {
      fail(e && e.stack ? e.stack : String(e));
    }
  }

  window.GTCTLC_PLAYER = {start};
})();
