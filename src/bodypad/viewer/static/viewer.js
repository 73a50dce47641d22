// bodypad live viewer: a small perspective renderer on a 2D canvas, fed by the /stream SSE endpoint.
//
// World frame is z-up, metres; the user faces +x after calibration. The page keeps the newest frame
// only and draws it on the next animation frame (older frames are never queued).
// For tests and tools: window.bodypad.lastFrame (newest received), window.bodypad.lastDrawn (the
// frame on the canvas now) and the JSON text of <pre id="bodypad-status">.
(function () {
  "use strict";

  const COLOURS = { ok: "#35c46a", stale: "#8c939d", rom: "#ff4d4d" };
  const JOINT_COLOUR = "#e8ecf1";
  const GRID_COLOUR = "rgba(140, 150, 165, 0.28)";
  const GRID_AXIS_COLOUR = "rgba(140, 150, 165, 0.6)";
  const BACKGROUND = "#14171c";
  const GRID_STEP_M = 0.5;
  const GRID_HALF_M = 4.0;
  const LIMB_WIDTH_M = 0.045;
  const WATCHDOG_MS = 6000;   // no message for this long: reconnect (the server pings every 2 s)
  const RECONNECT_MS = 1000;
  const HOME = { yaw: 0.55, pitch: 0.22, dist: 3.6, fovY: 0.8 };

  const canvas = document.getElementById("view");
  const ctx = canvas.getContext("2d");
  const statusEl = document.getElementById("bodypad-status");
  const connectionEl = document.getElementById("connection");
  const infoEl = document.getElementById("info");
  const followEl = document.getElementById("follow");

  const camera = { yaw: HOME.yaw, pitch: HOME.pitch, dist: HOME.dist, target: [0, 0, 0.9], targetSet: false };
  const status = {
    connected: false, session: null, connects: 0, reconnects: 0, frames_received: 0, frames_drawn: 0,
    last_frame_id: null, last_drawn_id: null, last_drawn_t_s: null, fps: 0, error: null,
  };
  let topology = null;     // {joints, segments: [[name, parent, child]], segment_states}
  let latest = null;       // newest frame received
  let drawn = null;        // frame on the canvas
  let dirty = true;        // camera moved or canvas resized
  let source = null;
  let lastMessageMs = 0;
  let reconnectTimer = null;
  const drawTimes = [];

  window.bodypad = {
    get lastFrame() { return latest; },
    get lastDrawn() { return drawn; },
    get topology() { return topology; },
    status: status,
    camera: camera,
    resetView: resetView,
  };

  // ---------------------------------------------------------------- stream
  function connect() {
    if (source) source.close();
    clearTimeout(reconnectTimer);
    reconnectTimer = null;
    lastMessageMs = performance.now();
    source = new EventSource("/stream");
    source.addEventListener("hello", function (e) {
      const hello = JSON.parse(e.data);
      topology = hello;
      if (status.session !== hello.session) { latest = null; }
      status.session = hello.session;
      status.connected = true;
      status.connects += 1;
      status.error = null;
      lastMessageMs = performance.now();
      showConnection();
    });
    source.addEventListener("frame", function (e) {
      latest = JSON.parse(e.data);
      status.frames_received += 1;
      status.last_frame_id = latest.id;
      lastMessageMs = performance.now();
    });
    source.addEventListener("ping", function () { lastMessageMs = performance.now(); });
    source.onerror = function () {
      status.connected = false;
      status.error = "stream interrupted";
      showConnection();
      if (source.readyState === EventSource.CLOSED) scheduleReconnect();
    };
  }

  function scheduleReconnect() {
    if (reconnectTimer !== null) return;
    reconnectTimer = setTimeout(function () { status.reconnects += 1; connect(); }, RECONNECT_MS);
  }

  setInterval(function () {   // the server went silent (restarted, or the network dropped): start again
    if (performance.now() - lastMessageMs > WATCHDOG_MS) {
      status.connected = false;
      showConnection();
      status.reconnects += 1;
      connect();
    }
  }, 1000);

  function showConnection() {
    connectionEl.textContent = status.connected ? "live" : "reconnecting…";
    connectionEl.className = "badge " + (status.connected ? "on" : "off");
  }

  // ---------------------------------------------------------------- camera and projection
  function resetView() {
    camera.yaw = HOME.yaw; camera.pitch = HOME.pitch; camera.dist = HOME.dist;
    camera.targetSet = false;
    dirty = true;
  }

  function view(width, height) {
    const t = camera.target;
    const cp = Math.cos(camera.pitch), sp = Math.sin(camera.pitch);
    const eye = [t[0] + camera.dist * cp * Math.cos(camera.yaw), t[1] + camera.dist * cp * Math.sin(camera.yaw),
                 t[2] + camera.dist * sp];
    const f = norm(sub(t, eye));
    const r = norm(cross(f, [0, 0, 1]));
    const u = cross(r, f);
    const focal = (height / 2) / Math.tan(HOME.fovY / 2);
    return { eye: eye, f: f, r: r, u: u, focal: focal, cx: width / 2, cy: height / 2 };
  }

  function project(v, p) {   // world point -> [x px, y px, depth m], or null behind the camera
    const d = sub(p, v.eye);
    const z = dot(d, v.f);
    if (z < 0.05) return null;
    return [v.cx + v.focal * dot(d, v.r) / z, v.cy - v.focal * dot(d, v.u) / z, z];
  }

  function sub(a, b) { return [a[0] - b[0], a[1] - b[1], a[2] - b[2]]; }
  function dot(a, b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
  function cross(a, b) { return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]; }
  function norm(a) { const n = Math.hypot(a[0], a[1], a[2]) || 1; return [a[0] / n, a[1] / n, a[2] / n]; }

  // ---------------------------------------------------------------- drawing
  function resize() {
    const dpr = window.devicePixelRatio || 1;
    const w = Math.max(1, Math.round(canvas.clientWidth * dpr)), h = Math.max(1, Math.round(canvas.clientHeight * dpr));
    if (canvas.width !== w || canvas.height !== h) { canvas.width = w; canvas.height = h; dirty = true; }
  }

  function drawGrid(v, centre) {
    const cx = Math.round(centre[0] / GRID_STEP_M) * GRID_STEP_M, cy = Math.round(centre[1] / GRID_STEP_M) * GRID_STEP_M;
    const n = Math.round(GRID_HALF_M / GRID_STEP_M);
    ctx.lineWidth = 1;
    for (let axis = 0; axis < 2; axis++) {
      for (let i = -n; i <= n; i++) {
        const fixed = (axis === 0 ? cx : cy) + i * GRID_STEP_M;
        ctx.strokeStyle = Math.abs(fixed) < 1e-9 ? GRID_AXIS_COLOUR : GRID_COLOUR;
        ctx.beginPath();
        for (let j = -n; j < n; j++) {   // short pieces, so lines crossing behind the camera clip cleanly
          const a0 = (axis === 0 ? cy : cx) + j * GRID_STEP_M, a1 = a0 + GRID_STEP_M;
          const p = project(v, axis === 0 ? [fixed, a0, 0] : [a0, fixed, 0]);
          const q = project(v, axis === 0 ? [fixed, a1, 0] : [a1, fixed, 0]);
          if (p && q) { ctx.moveTo(p[0], p[1]); ctx.lineTo(q[0], q[1]); }
        }
        ctx.stroke();
      }
    }
  }

  function draw() {
    resize();
    const frame = latest;
    if (!dirty && frame === drawn) return;
    const w = canvas.width, h = canvas.height;
    ctx.fillStyle = BACKGROUND;
    ctx.fillRect(0, 0, w, h);
    if (frame && topology && followEl.checked) {
      const pelvis = frame.joints[0];
      if (pelvis && pelvis[0] !== null) {
        if (!camera.targetSet) { camera.target = [pelvis[0], pelvis[1], pelvis[2]]; camera.targetSet = true; }
        const k = 0.15;   // ease towards the body, so walking is seen against the floor grid
        camera.target = [camera.target[0] + k * (pelvis[0] - camera.target[0]),
                         camera.target[1] + k * (pelvis[1] - camera.target[1]),
                         camera.target[2] + k * (pelvis[2] - camera.target[2])];
      }
    }
    const v = view(w, h);
    drawGrid(v, camera.target);
    if (frame && topology) {
      const pts = frame.joints.map(function (p) { return p && p[0] !== null ? project(v, p) : null; });
      const segs = [];
      topology.segments.forEach(function (s, i) {
        const a = pts[s[1]], b = pts[s[2]];
        if (a && b) segs.push({ a: a, b: b, z: (a[2] + b[2]) / 2, state: frame.segments[i] || "stale" });
      });
      segs.sort(function (x, y) { return y.z - x.z; });   // far first
      ctx.lineCap = "round";
      segs.forEach(function (s) {
        ctx.strokeStyle = COLOURS[s.state] || COLOURS.stale;
        ctx.lineWidth = Math.max(2, v.focal * LIMB_WIDTH_M / s.z);
        ctx.beginPath(); ctx.moveTo(s.a[0], s.a[1]); ctx.lineTo(s.b[0], s.b[1]); ctx.stroke();
      });
      ctx.fillStyle = JOINT_COLOUR;
      pts.forEach(function (p) {
        if (!p) return;
        ctx.beginPath(); ctx.arc(p[0], p[1], Math.max(2, v.focal * 0.018 / p[2]), 0, 2 * Math.PI); ctx.fill();
      });
    }
    dirty = false;
    if (frame !== drawn && frame) {
      drawn = frame;
      status.frames_drawn += 1;
      status.last_drawn_id = frame.id;
      status.last_drawn_t_s = frame.t_s;
      const now = performance.now();
      drawTimes.push(now);
      while (drawTimes.length && drawTimes[0] < now - 1000) drawTimes.shift();
      status.fps = drawTimes.length;
    }
  }

  function loop() {
    try { draw(); } catch (err) { status.error = String(err); }
    requestAnimationFrame(loop);
  }

  // ---------------------------------------------------------------- panels (a few times per second)
  function esc(text) {
    return String(text === null || text === undefined ? "–" : text).replace(/[&<>"]/g, function (c) {
      return { "&": "&amp;", "<": "&lt;", ">": "&gt;", '"': "&quot;" }[c];
    });
  }

  function num(x, digits) { return typeof x === "number" ? x.toFixed(digits) : "–"; }

  function renderSensors(rows) {
    const el = document.getElementById("sensors");
    if (!rows) return;
    el.className = "";
    let html = "<table><tr><th>sensor</th><th>Hz</th><th>lost</th><th>dropped</th><th>batt %</th>" +
      "<th>RSSI dBm</th><th>calibration</th></tr>";
    rows.forEach(function (r) {
      html += "<tr class='" + (r.stale ? "stale" : "") + "'><td>" + esc(r.name || ("#" + r.sensor_id)) +
        (r.stale ? " (stale)" : "") + "</td><td>" + num(r.rate_hz, 0) + "</td><td>" + esc(r.lost) + "</td><td>" +
        esc(r.device_dropped) + "</td><td>" + esc(r.battery_pct) + "</td><td>" + esc(r.rssi_dbm) + "</td><td>" +
        esc(r.calibration) + "</td></tr>";
    });
    el.innerHTML = html + "</table>";
  }

  function renderRules(rules) {
    const el = document.getElementById("rules");
    if (!rules) return;
    el.className = "";
    let html = "<div class='muted'>" + esc(rules.profile) + (rules.layer ? " · layer " + esc(rules.layer) : "") +
      (rules.paused ? " · paused" : "") + "</div>";
    (rules.rules || []).forEach(function (r) {
      const tags = [];
      if (r.enabled === false) tags.push("<span class='tag'>off</span>");
      if (r.armed) tags.push("<span class='tag armed'>armed</span>");
      if (r.firing) tags.push("<span class='tag firing'>firing</span>");
      if (r.held && r.held.length) tags.push("<span class='tag held'>holds " + esc(r.held.join(" ")) + "</span>");
      if (r.stale && r.stale.length) tags.push("<span class='tag stale'>stale</span>");
      html += "<div class='rule'><span>" + esc(r.name) + " <span class='muted'>→ " + esc(r.target) + "</span></span><span>" +
        tags.join("") + "</span></div>";
    });
    const held = rules.held;
    if (held && (Array.isArray(held) ? held.length : Object.keys(held).length)) {
      html += "<div>held: " + esc(Array.isArray(held) ? held.join(" ") : Object.keys(held).join(" ")) + "</div>";
    }
    el.innerHTML = html;
  }

  function renderFeatures(features) {
    const el = document.getElementById("features");
    if (!features) return;
    el.className = "";
    let html = "";
    Object.keys(features).forEach(function (name) {
      const f = features[name];
      const value = typeof f.value === "boolean" ? (f.value ? 1 : 0) : f.value;
      let lo = f.limits ? f.limits[0] : null, hi = f.limits ? f.limits[1] : null;
      if (lo === null || hi === null) { lo = Math.min(0, value || 0); hi = Math.max(1, value || 0); }
      const span = hi - lo || 1;
      const pos = function (x) { return Math.max(0, Math.min(100, 100 * (x - lo) / span)); };
      const zero = pos(Math.max(lo, Math.min(hi, 0))), at = typeof value === "number" ? pos(value) : zero;
      let bar = "<div class='fill' style='left:" + Math.min(zero, at) + "%;width:" + Math.abs(at - zero) + "%'></div>";
      (f.thresholds || []).forEach(function (t) { if (typeof t === "number") bar += "<div class='mark' style='left:" + pos(t) + "%'></div>"; });
      const shown = typeof f.value === "number" ? f.value.toFixed(2) : esc(f.value);
      html += "<div class='gauge" + (f.fresh ? "" : " notfresh") + "'><div class='label'><span>" + esc(name) +
        "</span><span>" + shown + " " + esc(f.unit || "") + "</span></div><div class='bar'>" + bar + "</div></div>";
    });
    el.innerHTML = html || "<span class='muted'>no features</span>";
  }

  function renderCalibration(c, calibrated) {
    const el = document.getElementById("calibration");
    if (!c) {
      el.className = "muted";
      el.textContent = calibrated ? "calibrated" : "not calibrated yet";
      return;
    }
    el.className = "";
    let html = "";
    if (c.pose) html += "<div>pose: <b>" + esc(c.pose) + "</b></div>";
    if (c.text) html += "<div class='text'>" + esc(c.text) + "</div>";
    if (typeof c.countdown_s === "number") html += "<div class='countdown'>" + Math.ceil(c.countdown_s) + "</div>";
    if (c.suspect_sensors && c.suspect_sensors.length) {
      html += "<div class='suspect'>check mounting: " + esc(c.suspect_sensors.join(", ")) + "</div>";
    }
    el.innerHTML = html;
  }

  function renderPanels() {
    const f = drawn;
    if (f) {
      renderSensors(f.sensors);
      renderRules(f.rules);
      renderFeatures(f.features);
      renderCalibration(f.calibration, f.calibrated);
      infoEl.textContent = "t " + num(f.t_s, 2) + " s · " + status.fps + " fps" +
        (f.gait ? " · support " + f.gait.support + (f.gait.walking ? " · walking" : "") : "");
    }
    statusEl.textContent = JSON.stringify(status, null, 1);
  }

  // ---------------------------------------------------------------- input
  let dragging = null;
  canvas.addEventListener("pointerdown", function (e) {
    dragging = { x: e.clientX, y: e.clientY };
    canvas.setPointerCapture(e.pointerId);
  });
  canvas.addEventListener("pointermove", function (e) {
    if (!dragging) return;
    camera.yaw -= (e.clientX - dragging.x) * 0.008;
    camera.pitch = Math.max(-1.45, Math.min(1.45, camera.pitch + (e.clientY - dragging.y) * 0.008));
    dragging = { x: e.clientX, y: e.clientY };
    dirty = true;
  });
  canvas.addEventListener("pointerup", function () { dragging = null; });
  canvas.addEventListener("wheel", function (e) {
    e.preventDefault();
    camera.dist = Math.max(0.6, Math.min(25, camera.dist * Math.exp(e.deltaY * 0.001)));
    dirty = true;
  }, { passive: false });
  canvas.addEventListener("dblclick", resetView);
  document.getElementById("reset").addEventListener("click", resetView);
  window.addEventListener("keydown", function (e) { if (e.key === "r" || e.key === "R") resetView(); });
  window.addEventListener("resize", function () { dirty = true; });

  showConnection();
  connect();
  setInterval(renderPanels, 200);
  requestAnimationFrame(loop);
})();
