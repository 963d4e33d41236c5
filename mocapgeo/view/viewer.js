// mocapgeo viewer: plays the clips of the page data in a perspective canvas scene.
// Positions come precomputed (forward kinematics in Python), so this file only projects
// points, draws, keeps the clock and answers the controls. window.mocapgeo exposes what
// the renderer reads, for tests and scripts.
"use strict";
(function () {
  const T0 = performance.now();
  const DATA = JSON.parse(document.getElementById("mocapgeo-data").textContent);
  const $ = (id) => document.getElementById(id);
  // scene sizes, in body heights
  const LANE_GAP = 0.6, JOINT_RADIUS = 0.018, BONE_WIDTH = 0.014, GRID_STEP = 0.5;
  const TRAIL_SECONDS = 2, SEAM_FLASH_FRAMES = 3, NEAR = 0.05, FOV = 0.8;
  const JOINT_EDGE = "rgba(0,0,0,0.35)", FLASH = "#ff1f4b", BACKGROUND = "#fbfbfa", GRID = "#d9d9d4", SHADOW = "rgba(0,0,0,0.10)";
  const VIRIDIS = ["#440154", "#3b528b", "#21918c", "#5ec962", "#fde725"];

  function decode(b64) {
    // the built-in decoder where the browser has it (about 3x faster), else atob
    if (Uint8Array.fromBase64) return new Float32Array(Uint8Array.fromBase64(b64).buffer);
    const s = atob(b64), n = s.length, u = new Uint8Array(n);
    for (let i = 0; i < n; i++) u[i] = s.charCodeAt(i);
    return new Float32Array(u.buffer);
  }

  const clips = DATA.clips.map((c, i) => ({
    index: i, label: c.label, n: c.frames, p: c.points, fps: c.fps, height: c.height,
    origin: c.origin, parents: c.parents, feet: c.feet, seams: c.seams, colour: c.colour,
    lo: c.lo, hi: c.hi, pos: decode(c.data), drawnFrame: -1, drawnOffset: [0, 0, 0],
  }));
  const tracks = DATA.tracks.map((t) => ({ label: t.label, clips: t.clips, values: t.values,
    valueName: t.value_name, chosen: 0 }));

  const state = {
    playing: false, t: 0, speed: 1, loop: true, sync: DATA.sync, trails: DATA.trails,
    follow: false, expand: false, dirty: true, lanes: [], period: 1,
    cam: { yaw: 0.6, pitch: 0.3, dist: 4, target: [0, 0.5, 0] },
  };

  // ---- lanes: which clips are shown and where --------------------------------------------
  function layout() {
    const lanes = [];
    for (const t of tracks) {
      if (!t.clips.length) continue;
      const shown = state.expand ? t.clips : [t.clips[t.chosen]];
      for (const ci of shown) lanes.push({ clip: clips[ci], track: t, offset: [0, 0, 0] });
    }
    // side by side along the horizontal axis the takes travel least along
    let ex = 0, ez = 0;
    for (const l of lanes) { ex += l.clip.hi[0] - l.clip.lo[0]; ez += l.clip.hi[2] - l.clip.lo[2]; }
    const axis = ex <= ez ? 0 : 2;
    let at = 0;
    for (const l of lanes) {
      l.offset[axis] = at - l.clip.lo[axis];
      at += l.clip.hi[axis] - l.clip.lo[axis] + LANE_GAP;
    }
    const mid = (at - LANE_GAP) / 2;
    for (const l of lanes) l.offset[axis] -= mid;
    state.lanes = lanes;
    state.period = period();
    frameScene();
    state.dirty = true;
  }

  function frameScene() {
    let lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
    for (const l of state.lanes) {
      for (let a = 0; a < 3; a++) {
        lo[a] = Math.min(lo[a], l.clip.lo[a] + l.offset[a]);
        hi[a] = Math.max(hi[a], l.clip.hi[a] + l.offset[a]);
      }
    }
    if (!state.lanes.length) { lo = [-1, 0, -1]; hi = [1, 1, 1]; }
    state.cam.target = [(lo[0] + hi[0]) / 2, 0.5, (lo[2] + hi[2]) / 2];
    const span = Math.max(hi[0] - lo[0], hi[2] - lo[2], 1.5);
    state.cam.dist = 0.62 * span / Math.tan(FOV / 2);
    state.bounds = { lo, hi };
  }

  // ---- clock ---------------------------------------------------------------------------------
  function period() {
    if (!state.lanes.length) return 1;
    if (state.sync === "normalized") { const c = state.lanes[0].clip; return c.n / c.fps; }
    return Math.max(...state.lanes.map((l) => l.clip.n / l.clip.fps));
  }

  function frameOf(c) {
    let f;
    if (state.sync === "normalized") f = Math.floor((state.t / state.period) * c.n);
    else f = Math.floor(state.t * c.fps + 1e-9);
    if (state.loop && state.sync === "real") f %= c.n;
    return Math.max(0, Math.min(c.n - 1, f));
  }

  function advance(dt) {
    state.t += dt * state.speed;
    if (state.t >= state.period) {
      if (state.loop) state.t %= state.period;
      else { state.t = state.period - 1e-6; state.playing = false; }
    }
    state.dirty = true;
  }

  function seekFrame(c, f) {
    state.t = state.sync === "normalized" ? ((f + 0.5) / c.n) * state.period : (f + 0.5) / c.fps;
    state.dirty = true;
  }

  // ---- camera and projection -------------------------------------------------------------
  const canvas = $("scene"), ctx = canvas.getContext("2d");
  let W = 1, H = 1, focal = 1, eye = [0, 0, 0], right = [1, 0, 0], up = [0, 1, 0], fwd = [0, 0, 1];

  function setupCamera() {
    const dpr = window.devicePixelRatio || 1;
    const w = Math.max(1, Math.round(canvas.clientWidth * dpr));
    const h = Math.max(1, Math.round(canvas.clientHeight * dpr));
    if (canvas.width !== w || canvas.height !== h) { canvas.width = w; canvas.height = h; }
    W = w; H = h; focal = H / (2 * Math.tan(FOV / 2));
    const c = state.cam, cp = Math.cos(c.pitch);
    eye = [c.target[0] + c.dist * cp * Math.sin(c.yaw), c.target[1] + c.dist * Math.sin(c.pitch),
      c.target[2] + c.dist * cp * Math.cos(c.yaw)];
    fwd = norm(sub(c.target, eye));
    right = norm(cross(fwd, [0, 1, 0]));
    up = cross(right, fwd);
  }
  const sub = (a, b) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
  const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
  const norm = (a) => { const l = Math.hypot(a[0], a[1], a[2]) || 1; return [a[0] / l, a[1] / l, a[2] / l]; };

  // camera coordinates of a world point into out[0..2] (x right, y up, z depth)
  function toCam(x, y, z, out) {
    const dx = x - eye[0], dy = y - eye[1], dz = z - eye[2];
    out[0] = dx * right[0] + dy * right[1] + dz * right[2];
    out[1] = dx * up[0] + dy * up[1] + dz * up[2];
    out[2] = dx * fwd[0] + dy * fwd[1] + dz * fwd[2];
  }
  const sx = (c) => W / 2 + (c[0] * focal) / c[2];
  const sy = (c) => H / 2 - (c[1] * focal) / c[2];

  // a world segment, clipped at the near plane; false if wholly behind it
  const ca = [0, 0, 0], cb = [0, 0, 0];
  function segment(x0, y0, z0, x1, y1, z1) {
    toCam(x0, y0, z0, ca); toCam(x1, y1, z1, cb);
    if (ca[2] < NEAR && cb[2] < NEAR) return false;
    if (ca[2] < NEAR || cb[2] < NEAR) {
      const [p, q] = ca[2] < NEAR ? [ca, cb] : [cb, ca];
      const s = (NEAR - p[2]) / (q[2] - p[2]);
      for (let a = 0; a < 3; a++) p[a] += s * (q[a] - p[a]);
    }
    return true;
  }

  // ---- drawing ------------------------------------------------------------------------------
  // Each figure is drawn in three batched paths (floor shadow, bones, joints), figures back to
  // front by the depth of their root; line widths and joint sizes follow that depth.
  function flashing(c, f) {
    for (const s of c.seams) if (Math.abs(f - s) < SEAM_FLASH_FRAMES) return true;
    return false;
  }

  function drawGrid() {
    const b = state.bounds, m = 1.0;
    const x0 = Math.floor((b.lo[0] - m) / GRID_STEP) * GRID_STEP, x1 = Math.ceil((b.hi[0] + m) / GRID_STEP) * GRID_STEP;
    const z0 = Math.floor((b.lo[2] - m) / GRID_STEP) * GRID_STEP, z1 = Math.ceil((b.hi[2] + m) / GRID_STEP) * GRID_STEP;
    ctx.strokeStyle = GRID; ctx.lineWidth = 1;
    ctx.beginPath();
    for (let x = x0; x <= x1 + 1e-9; x += GRID_STEP) {
      if (segment(x, 0, z0, x, 0, z1)) { ctx.moveTo(sx(ca), sy(ca)); ctx.lineTo(sx(cb), sy(cb)); }
    }
    for (let z = z0; z <= z1 + 1e-9; z += GRID_STEP) {
      if (segment(x0, 0, z, x1, 0, z)) { ctx.moveTo(sx(ca), sy(ca)); ctx.lineTo(sx(cb), sy(cb)); }
    }
    ctx.stroke();
  }

  function drawTrails(lane, f) {
    const c = lane.clip, o = lane.offset, P = c.p, pos = c.pos;
    const from = Math.max(0, f - Math.round(TRAIL_SECONDS * c.fps));
    ctx.strokeStyle = c.colour; ctx.globalAlpha = 0.55; ctx.lineWidth = Math.max(1, H / 400);
    for (const j of c.feet) {
      ctx.beginPath();
      let open = false;
      for (let k = from + 1; k <= f; k++) {
        const a = ((k - 1) * P + j) * 3, b = (k * P + j) * 3;
        if (segment(pos[a] + o[0], pos[a + 1], pos[a + 2] + o[2], pos[b] + o[0], pos[b + 1], pos[b + 2] + o[2])) {
          if (!open) { ctx.moveTo(sx(ca), sy(ca)); open = true; }
          ctx.lineTo(sx(cb), sy(cb));
        } else open = false;
      }
      ctx.stroke();
    }
    ctx.globalAlpha = 1;
  }

  function drawFigure(lane, f) {
    const c = lane.clip, o = lane.offset, P = c.p, pos = c.pos, base = f * P * 3;
    const colour = flashing(c, f) ? FLASH : c.colour;
    c.drawnFrame = f; c.drawnOffset = o.slice();
    toCam(pos[base] + o[0], pos[base + 1] + o[1], pos[base + 2] + o[2], ca);
    const depth = Math.max(NEAR, ca[2]);
    ctx.strokeStyle = SHADOW; ctx.lineWidth = Math.max(1, (BONE_WIDTH * focal) / depth);
    ctx.beginPath();
    for (let j = 0; j < P; j++) {
      const q = c.parents[j];
      if (q < 0) continue;
      const a = base + j * 3, b = base + q * 3;
      if (segment(pos[a] + o[0], 0, pos[a + 2] + o[2], pos[b] + o[0], 0, pos[b + 2] + o[2])) {
        ctx.moveTo(sx(ca), sy(ca)); ctx.lineTo(sx(cb), sy(cb));
      }
    }
    ctx.stroke();
    ctx.strokeStyle = colour; ctx.lineWidth = Math.max(1, (2 * BONE_WIDTH * focal) / depth);
    ctx.beginPath();
    for (let j = 0; j < P; j++) {
      const q = c.parents[j];
      if (q < 0) continue;
      const a = base + j * 3, b = base + q * 3;
      if (segment(pos[a] + o[0], pos[a + 1] + o[1], pos[a + 2] + o[2], pos[b] + o[0], pos[b + 1] + o[1], pos[b + 2] + o[2])) {
        ctx.moveTo(sx(ca), sy(ca)); ctx.lineTo(sx(cb), sy(cb));
      }
    }
    ctx.stroke();
    ctx.fillStyle = colour; ctx.strokeStyle = JOINT_EDGE; ctx.lineWidth = 1;
    ctx.beginPath();
    for (let j = 0; j < P; j++) {
      const a = base + j * 3;
      toCam(pos[a] + o[0], pos[a + 1] + o[1], pos[a + 2] + o[2], ca);
      if (ca[2] < NEAR) continue;
      const x = sx(ca), y = sy(ca), r = Math.max(1.5, (JOINT_RADIUS * focal) / ca[2]);
      ctx.moveTo(x + r, y); ctx.arc(x, y, r, 0, 2 * Math.PI);
    }
    ctx.fill(); ctx.stroke();
    // label above the head
    toCam(pos[base] + o[0], c.hi[1] + 0.15, pos[base + 2] + o[2], ca);
    lane.labelAt = ca[2] > NEAR ? [sx(ca), sy(ca)] : null;
  }

  function rootDepth(lane) {
    const c = lane.clip, b = frameOf(c) * c.p * 3, o = lane.offset;
    toCam(c.pos[b] + o[0], c.pos[b + 1] + o[1], c.pos[b + 2] + o[2], ca);
    return ca[2];
  }

  function draw() {
    setupCamera();
    ctx.fillStyle = BACKGROUND; ctx.fillRect(0, 0, W, H);
    drawGrid();
    if (state.follow && state.lanes.length) {
      // keep the roots in view: target the mean root over the lanes
      let x = 0, z = 0;
      for (const l of state.lanes) { const c = l.clip, b = frameOf(c) * c.p * 3; x += c.pos[b] + l.offset[0]; z += c.pos[b + 2] + l.offset[2]; }
      state.cam.target[0] = x / state.lanes.length; state.cam.target[2] = z / state.lanes.length;
    }
    const order = state.lanes.map((l) => [rootDepth(l), l]).sort((a, b) => b[0] - a[0]);
    ctx.lineCap = "round"; ctx.lineJoin = "round";
    for (const [, l] of order) {
      const f = frameOf(l.clip);
      if (state.trails) drawTrails(l, f);
      drawFigure(l, f);
    }
    ctx.font = `${Math.round(12 * (window.devicePixelRatio || 1))}px system-ui, sans-serif`;
    ctx.textAlign = "center"; ctx.fillStyle = "#333";
    for (const l of state.lanes) {
      if (!l.labelAt) continue;
      const f = l.clip.drawnFrame;
      const seam = flashing(l.clip, f) && l.clip.seams.length ? "  seam" : "";
      ctx.fillStyle = seam ? FLASH : "#333";
      ctx.fillText(`${l.clip.label}  ${f}/${l.clip.n - 1}${seam}`, l.labelAt[0], l.labelAt[1]);
    }
    state.dirty = false;
    state.draws += 1;
  }
  state.draws = 0;

  // ---- controls -------------------------------------------------------------------------------
  function updateControls() {
    const c = state.lanes.length ? state.lanes[0].clip : null;
    const f = c ? frameOf(c) : 0;
    $("frame").textContent = c ? `frame ${f} / ${c.n - 1}` : "no motion";
    $("time").textContent = c ? `${(f / c.fps).toFixed(3)} s` : "";
    $("play").textContent = state.playing ? "pause" : "play";
    if (!scrubbing) $("scrub").value = String(Math.round((state.t / state.period) * 1000));
  }

  let scrubbing = false;
  $("play").addEventListener("click", () => { state.playing ? pause() : play(); });
  $("scrub").addEventListener("input", (e) => { scrubbing = true; state.t = (Number(e.target.value) / 1000) * state.period; state.dirty = true; });
  $("scrub").addEventListener("change", () => { scrubbing = false; });
  $("speed").addEventListener("change", (e) => { state.speed = Number(e.target.value); });
  $("loop").addEventListener("change", (e) => { state.loop = e.target.checked; state.dirty = true; });
  $("sync").value = state.sync;
  $("sync").addEventListener("change", (e) => {
    const u = state.t / state.period; state.sync = e.target.value; state.period = period();
    state.t = u * state.period; state.dirty = true;
  });
  $("trails").checked = state.trails;
  $("trails").addEventListener("change", (e) => { state.trails = e.target.checked; state.dirty = true; });
  $("follow").addEventListener("change", (e) => { state.follow = e.target.checked; if (!state.follow) frameScene(); state.dirty = true; });
  document.addEventListener("keydown", (e) => {
    if (e.code === "Space" && e.target.tagName !== "INPUT" && e.target.tagName !== "SELECT") {
      e.preventDefault(); state.playing ? pause() : play();
    }
  });

  const sliderTrack = tracks.find((t) => t.clips.length > 1 && t.values.length === t.clips.length);
  if (sliderTrack) {
    $("slider-box").hidden = false;
    $("slider-name").textContent = sliderTrack.valueName;
    $("slider").max = String(sliderTrack.clips.length - 1);
    const show = () => { $("slider-value").textContent = sliderTrack.values[sliderTrack.chosen].toFixed(2); };
    $("slider").addEventListener("input", (e) => { sliderTrack.chosen = Number(e.target.value); show(); layout(); });
    $("expand").addEventListener("change", (e) => { state.expand = e.target.checked; layout(); });
    show();
  }

  // orbit (drag), pan (shift or right drag), zoom (wheel)
  let drag = null;
  canvas.addEventListener("contextmenu", (e) => e.preventDefault());
  canvas.addEventListener("pointerdown", (e) => { drag = { x: e.clientX, y: e.clientY, pan: e.shiftKey || e.button === 2 }; canvas.setPointerCapture(e.pointerId); });
  canvas.addEventListener("pointerup", () => { drag = null; });
  canvas.addEventListener("pointermove", (e) => {
    if (!drag) return;
    const dx = e.clientX - drag.x, dy = e.clientY - drag.y, c = state.cam;
    drag.x = e.clientX; drag.y = e.clientY;
    if (drag.pan) {
      const s = c.dist / (focal / (window.devicePixelRatio || 1));
      for (let a = 0; a < 3; a++) c.target[a] += (-dx * right[a] + dy * up[a]) * s;
    } else {
      c.yaw -= dx * 0.008;
      c.pitch = Math.max(-0.1, Math.min(1.5, c.pitch + dy * 0.008));
    }
    state.dirty = true;
  });
  canvas.addEventListener("wheel", (e) => { e.preventDefault(); state.cam.dist *= Math.exp(e.deltaY * 0.001); state.dirty = true; }, { passive: false });
  window.addEventListener("resize", () => { state.dirty = true; });

  function play() { state.playing = true; last = null; }
  function pause() { state.playing = false; state.dirty = true; }

  let last = null;
  function tick(now) {
    if (state.playing && last !== null) advance(Math.min(0.25, (now - last) / 1000));
    last = now;
    if (state.dirty || state.playing) { draw(); updateControls(); }
    requestAnimationFrame(tick);
  }

  // ---- side panel: tables, cluster figures ------------------------------------------------
  const side = $("side");
  function el(tag, attrs, text) {
    const e = document.createElement(tag);
    for (const k in attrs || {}) e.setAttribute(k, attrs[k]);
    if (text !== undefined) e.textContent = text;
    return e;
  }
  for (const t of DATA.tables) {
    side.classList.add("filled");
    side.appendChild(el("h2", {}, t.title));
    const table = el("table");
    const head = el("tr");
    for (const c of t.columns) head.appendChild(el("th", {}, c));
    table.appendChild(head);
    for (const r of t.rows) { const tr = el("tr"); for (const c of r) tr.appendChild(el("td", {}, c)); table.appendChild(tr); }
    side.appendChild(table);
  }

  function viridis(u) {
    const x = Math.max(0, Math.min(1, u)) * (VIRIDIS.length - 1), i = Math.min(VIRIDIS.length - 2, Math.floor(x)), s = x - i;
    const a = parseInt(VIRIDIS[i].slice(1), 16), b = parseInt(VIRIDIS[i + 1].slice(1), 16);
    const ch = (k) => Math.round(((a >> k) & 255) * (1 - s) + ((b >> k) & 255) * s);
    return [ch(16), ch(8), ch(0)];
  }

  function selectLeaf(item) {
    const cl = DATA.cluster, ci = cl.clip_of[item];
    if (ci < 0 || !tracks.length) return false;
    tracks[0].chosen = tracks[0].clips.indexOf(ci);
    layout();
    state.t = 0;
    for (const e of side.querySelectorAll(".leaf")) e.classList.toggle("current", Number(e.dataset.item) === item);
    play();
    return true;
  }

  function clusterPanel() {
    const cl = DATA.cluster, n = cl.names.length, NS = "http://www.w3.org/2000/svg";
    side.classList.add("filled", "wide");
    side.appendChild(el("h2", {}, "dendrogram (click a name to play it)"));
    // scipy's dendrogram coordinates: leaves at 5, 15, 25, ... along the leaf axis
    const rowH = 14, labelW = 150, treeW = 220, h = n * rowH + 20;
    const maxD = Math.max(1e-12, ...cl.dcoord.flat());
    const svg = document.createElementNS(NS, "svg");
    svg.setAttribute("width", String(labelW + treeW + 10)); svg.setAttribute("height", String(h));
    svg.setAttribute("id", "dendrogram");
    const ly = (v) => h - 10 - ((v - 5) / 10) * rowH - rowH / 2;
    const lx = (d) => labelW + 4 + (d / maxD) * treeW;
    cl.icoord.forEach((ic, k) => {
      const dc = cl.dcoord[k], path = document.createElementNS(NS, "polyline");
      path.setAttribute("points", ic.map((v, i) => `${lx(dc[i]).toFixed(1)},${ly(v).toFixed(1)}`).join(" "));
      path.setAttribute("fill", "none"); path.setAttribute("stroke", cl.link_colours[k]); path.setAttribute("stroke-width", "1.4");
      svg.appendChild(path);
    });
    cl.order.forEach((item, pos) => {
      const t = document.createElementNS(NS, "text");
      t.setAttribute("x", String(labelW)); t.setAttribute("y", String(ly(5 + 10 * pos) + 4));
      t.setAttribute("text-anchor", "end"); t.setAttribute("font-size", "11");
      t.setAttribute("fill", cl.leaf_colours[item]);
      t.setAttribute("class", cl.clip_of[item] >= 0 ? "leaf" : "");
      t.setAttribute("data-item", String(item)); t.setAttribute("data-name", cl.names[item]);
      t.textContent = cl.names[item];
      t.addEventListener("click", () => selectLeaf(item));
      svg.appendChild(t);
    });
    side.appendChild(svg);
    side.appendChild(el("h2", {}, "distances, ordered by the tree"));
    const cv = el("canvas", { id: "heatmap", width: String(n), height: String(n) });
    const img = cv.getContext("2d").createImageData(n, n), span = cl.vmax - cl.vmin || 1;
    for (let r = 0; r < n; r++) {
      for (let c = 0; c < n; c++) {
        // row 0 at the bottom, as the PNG (origin lower)
        const [R, G, B] = viridis((cl.matrix[r][c] - cl.vmin) / span), k = ((n - 1 - r) * n + c) * 4;
        img.data[k] = R; img.data[k + 1] = G; img.data[k + 2] = B; img.data[k + 3] = 255;
      }
    }
    cv.getContext("2d").putImageData(img, 0, 0);
    side.appendChild(cv);
    side.appendChild(el("p", { class: "note" }, `colour: ${cl.vmin.toPrecision(3)} (dark) to ${cl.vmax.toPrecision(3)} (light)`
      + (tracks.length ? "" : "; the motions are not in this page (the input was a matrix)")));
  }
  if (DATA.cluster) clusterPanel();

  // ---- the scripting interface ---------------------------------------------------------------
  const points = (c, f) => Array.from(c.pos.subarray(f * c.p * 3, (f + 1) * c.p * 3));
  window.mocapgeo = {
    clips: clips.map((c) => ({ label: c.label, frames: c.n, points: c.p, fps: c.fps, height: c.height, origin: c.origin })),
    // (points * 3) positions of clip m at frame f, in body heights from the clip's origin:
    // the array the renderer reads
    positions: (m, f) => points(clips[m], f),
    // the frame and positions clip m was last drawn with (null if not drawn)
    drawn: (m) => { const c = clips[m]; return c.drawnFrame < 0 ? null : { frame: c.drawnFrame, positions: points(c, c.drawnFrame) }; },
    visible: () => state.lanes.map((l) => l.clip.index),
    frame: (m) => frameOf(clips[m]),
    seek: (m, f) => { pause(); seekFrame(clips[m], f); draw(); updateControls(); return clips[m].drawnFrame; },
    play, pause,
    playing: () => state.playing,
    draws: () => state.draws,
    setSync: (mode) => { $("sync").value = mode; $("sync").dispatchEvent(new Event("change")); },
    selectLeaf: (item) => selectLeaf(item),
    // mean milliseconds of one full scene draw, over k draws
    bench: (k) => { const t0 = performance.now(); for (let i = 0; i < k; i++) { state.t = (i / k) * state.period; draw(); } return (performance.now() - t0) / k; },
  };

  layout();
  draw(); updateControls();
  // milliseconds from the start of this script to the first frame drawn
  window.mocapgeo.startupMs = performance.now() - T0;
  requestAnimationFrame(tick);
})();
