// The 3D view of asbuilt's deviation report: the model and the deviation-coloured scan, orbit / pan /
// zoom, layers, the colour scale, a click on a point shows its deviation and element, flags at each
// cluster's largest gap. A small WebGL2 viewer of asbuilt's own, inlined into the page, so the report opens
// offline with nothing fetched. Why not three.js: the pinned three 0.187.0 ships no single-file minified
// build (build/three.module.js imports three.core.js, 2.1 MB together), so inlining it would need a
// bundler and still weigh a hundred times this file; all the view needs is two shaders, an orbit camera
// and a point pick. The data come from the page's <script id="scene-…"> elements (src/inspect/html/scene.rs).
(function () {
  "use strict";
  const root = document.getElementById("view3d");
  const meta = JSON.parse(document.getElementById("scene-meta").textContent);
  function bytes(name) {
    const s = atob(document.getElementById("scene-" + name).textContent);
    const b = new Uint8Array(s.length);
    for (let i = 0; i < s.length; i++) b[i] = s.charCodeAt(i);
    return b.buffer;
  }
  const vertices = new Float32Array(bytes("vertices"));
  const indices = new Uint32Array(bytes("indices"));
  const points = new Float32Array(bytes("points"));
  const deviation = new Float32Array(bytes("deviation"));
  const element = new Uint16Array(bytes("element"));
  const layer = new Uint8Array(bytes("layer"));
  const n = deviation.length;
  const LAYERS = meta.classes.concat(["clutter"]);

  root.innerHTML =
    '<div class="bar"><span class="group">Model: ' + meta.classes.map((c, k) => '<label><input type="checkbox" data-model="' + k + '" checked>' + c + "</label>").join("") +
    '</span><span class="group">Scan: ' + LAYERS.map((c, k) => '<label><input type="checkbox" data-scan="' + k + '" checked>' + c + "</label>").join("") +
    '</span><label><input type="checkbox" data-flags checked>flags</label>' +
    '<label>colour span <select data-span><option value="2" selected>±2 tol</option><option value="1">±1 tol</option><option value="0.5">±0.5 tol</option><option value="0.25">±0.25 tol</option><option value="0.1">±0.1 tol</option></select></label>' +
    '<button data-view="reset">reset</button><button data-view="top">plan</button><button data-view="side">side</button></div>' +
    '<div class="stage"><canvas></canvas><div class="flags"></div><div class="scale"></div><div class="info">Drag: orbit · right-drag or shift-drag: pan · wheel: zoom · click a point or a flag.</div></div>' +
    '<p class="note">' + meta.points + " of " + meta.compared + " compared points shown (per grid cell the one of largest |deviation|); the statistics use every point.</p>";
  const canvas = root.querySelector("canvas");
  const info = root.querySelector(".info");
  const flagBox = root.querySelector(".flags");
  const gl = canvas.getContext("webgl2", { antialias: true, preserveDrawingBuffer: true });
  if (!gl) {
    info.textContent = "This browser has no WebGL2: the 3D view cannot be drawn (the rest of the report can).";
    window.asbuiltViewer = { ready: true, readyAt: performance.now(), webgl: false };
    return;
  }

  // Shaders: the model lit by a normal from screen-space derivatives; the points coloured by deviation
  // over the report's palette, in tolerances of their class, hidden by layer.
  const stops = meta.stops;
  const palette = "vec3 palette(float t) {\n" + stops.slice(0, -1).map((s, k) => {
    const [t0, c0] = s, [t1, c1] = stops[k + 1];
    const v = (c) => "vec3(" + c.map((x) => (x / 255).toFixed(4)).join(",") + ")";
    return (k < stops.length - 2 ? "if (t <= " + t1.toFixed(1) + ") " : "") + "return mix(" + v(c0) + "," + v(c1) + ",(t-(" + t0.toFixed(1) + "))/" + (t1 - t0).toFixed(1) + ");";
  }).join("\n") + "\n}\n";
  const MESH_VS = "#version 300 es\nuniform mat4 mvp; in vec3 pos; out vec3 wpos; void main() { wpos = pos; gl_Position = mvp * vec4(pos, 1.0); }";
  const MESH_FS = "#version 300 es\nprecision highp float; uniform vec3 colour; uniform vec3 light; in vec3 wpos; out vec4 frag;\n" +
    "void main() { vec3 nrm = normalize(cross(dFdx(wpos), dFdy(wpos))); float l = 0.55 + 0.45 * abs(dot(nrm, light)); frag = vec4(colour * l, 1.0); }";
  const POINT_VS = "#version 300 es\nuniform mat4 mvp; uniform float tol[5]; uniform float span; uniform int hidden; uniform float size;\n" +
    "in vec3 pos; in float dev; in float lay; out vec3 col;\n" + palette +
    "void main() { int k = int(lay + 0.5); gl_Position = mvp * vec4(pos, 1.0); gl_PointSize = size;\n" +
    " if (((hidden >> k) & 1) == 1) { gl_Position = vec4(2.0, 2.0, 2.0, 1.0); }\n" +
    " col = k == 4 ? vec3(0.63) : palette(clamp(dev / tol[k] * 2.0 / span, -2.0, 2.0)); }";
  const POINT_FS = "#version 300 es\nprecision highp float; in vec3 col; out vec4 frag; void main() { frag = vec4(col, 1.0); }";
  function program(vs, fs) {
    const p = gl.createProgram();
    for (const [type, src] of [[gl.VERTEX_SHADER, vs], [gl.FRAGMENT_SHADER, fs]]) {
      const s = gl.createShader(type);
      gl.shaderSource(s, src);
      gl.compileShader(s);
      if (!gl.getShaderParameter(s, gl.COMPILE_STATUS)) throw new Error(gl.getShaderInfoLog(s));
      gl.attachShader(p, s);
    }
    gl.linkProgram(p);
    if (!gl.getProgramParameter(p, gl.LINK_STATUS)) throw new Error(gl.getProgramInfoLog(p));
    return p;
  }
  const meshProg = program(MESH_VS, MESH_FS), pointProg = program(POINT_VS, POINT_FS);
  function buffer(target, data) {
    const b = gl.createBuffer();
    gl.bindBuffer(target, b);
    gl.bufferData(target, data, gl.STATIC_DRAW);
    return b;
  }
  function attribute(prog, name, data, size) {
    const loc = gl.getAttribLocation(prog, name);
    buffer(gl.ARRAY_BUFFER, data);
    gl.enableVertexAttribArray(loc);
    gl.vertexAttribPointer(loc, size, gl.FLOAT, false, 0, 0);
  }
  const meshVao = gl.createVertexArray();
  gl.bindVertexArray(meshVao);
  attribute(meshProg, "pos", vertices, 3);
  buffer(gl.ELEMENT_ARRAY_BUFFER, indices);
  const pointVao = gl.createVertexArray();
  gl.bindVertexArray(pointVao);
  attribute(pointProg, "pos", points, 3);
  attribute(pointProg, "dev", deviation, 1);
  attribute(pointProg, "lay", Float32Array.from(layer), 1);
  gl.bindVertexArray(null);
  const U = (p, name) => gl.getUniformLocation(p, name);

  // The framing: the structure's box (the terrain may spread far wider).
  const lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
  for (const e of meta.elements) {
    if (e.class === "terrain") continue;
    for (let k = e.first; k < e.first + e.count; k++) {
      const v = indices[k] * 3;
      for (let a = 0; a < 3; a++) { lo[a] = Math.min(lo[a], vertices[v + a]); hi[a] = Math.max(hi[a], vertices[v + a]); }
    }
  }
  if (!(lo[0] <= hi[0])) for (let a = 0; a < 3; a++) { lo[a] = -10; hi[a] = 10; }
  const centre = lo.map((v, a) => (v + hi[a]) / 2);
  const radius = Math.hypot(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]) / 2 || 10;
  const alongX = hi[0] - lo[0] >= hi[1] - lo[1];
  const cam = {};
  function view(kind) {
    cam.target = centre.slice();
    cam.dist = radius * 2.2;
    cam.yaw = (alongX ? -Math.PI / 2 : 0) + (kind === "reset" ? 0.35 : 0);
    cam.pitch = kind === "top" ? 1.5 : kind === "side" ? 0.02 : 0.35;
    draw();
  }

  // Matrices (column-major, as WebGL wants them).
  function mul(a, b) {
    const o = new Float32Array(16);
    for (let i = 0; i < 4; i++) for (let j = 0; j < 4; j++) {
      let s = 0;
      for (let k = 0; k < 4; k++) s += a[k * 4 + j] * b[i * 4 + k];
      o[i * 4 + j] = s;
    }
    return o;
  }
  function eye() {
    const c = Math.cos(cam.pitch);
    return [cam.target[0] + cam.dist * c * Math.cos(cam.yaw), cam.target[1] + cam.dist * c * Math.sin(cam.yaw), cam.target[2] + cam.dist * Math.sin(cam.pitch)];
  }
  function axes() {
    const e = eye();
    const f = cam.target.map((v, a) => v - e[a]), fl = Math.hypot(...f);
    const fw = f.map((v) => v / fl);
    let r = [fw[1], -fw[0], 0];
    const rl = Math.hypot(...r) || 1;
    r = r.map((v) => v / rl);
    const u = [r[1] * fw[2] - r[2] * fw[1], r[2] * fw[0] - r[0] * fw[2], r[0] * fw[1] - r[1] * fw[0]];
    return { e, fw, r, u };
  }
  function matrix() {
    const { e, fw, r, u } = axes();
    const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    const viewM = new Float32Array([r[0], u[0], -fw[0], 0, r[1], u[1], -fw[1], 0, r[2], u[2], -fw[2], 0, -dot(r, e), -dot(u, e), dot(fw, e), 1]);
    const near = Math.max(cam.dist / 500, 0.01), far = cam.dist + radius * 20, t = 1 / Math.tan(0.35);
    const aspect = canvas.width / canvas.height;
    const proj = new Float32Array([t / aspect, 0, 0, 0, 0, t, 0, 0, 0, 0, (far + near) / (near - far), -1, 0, 0, 2 * far * near / (near - far), 0]);
    return mul(proj, viewM);
  }
  function project(m, x, y, z) {
    const cx = m[0] * x + m[4] * y + m[8] * z + m[12], cy = m[1] * x + m[5] * y + m[9] * z + m[13], cw = m[3] * x + m[7] * y + m[11] * z + m[15];
    if (cw <= 0) return null;
    return [(cx / cw + 1) / 2 * canvas.clientWidth, (1 - cy / cw) / 2 * canvas.clientHeight, cw];
  }

  // Layers and the colour scale.
  const state = { model: 0, scan: 0, flags: true, span: 2 };
  root.querySelectorAll("input[data-model]").forEach((b) => b.addEventListener("change", () => { state.model ^= 1 << +b.dataset.model; draw(); }));
  root.querySelectorAll("input[data-scan]").forEach((b) => b.addEventListener("change", () => { state.scan ^= 1 << +b.dataset.scan; draw(); }));
  root.querySelector("input[data-flags]").addEventListener("change", (ev) => { state.flags = ev.target.checked; draw(); });
  root.querySelector("select[data-span]").addEventListener("change", (ev) => { state.span = +ev.target.value; scale(); draw(); });
  root.querySelectorAll("button[data-view]").forEach((b) => b.addEventListener("click", () => view(b.dataset.view)));
  function scale() {
    const grad = stops.map(([t, c]) => "rgb(" + c.join(",") + ") " + ((t + 2) * 25) + "%").join(",");
    const tolMm = meta.classes.map((c, k) => c + " ±" + (meta.tolerances_mm[k] * state.span) + " mm").join(", ");
    root.querySelector(".scale").innerHTML = '<div style="background:linear-gradient(to right,' + grad + ')"></div><span>−' + state.span + " tol</span><span>0</span><span>+" + state.span + " tol</span><small>" + tolMm + "</small>";
  }

  // Flags: a pin per cluster at its largest gap, positioned over the canvas at every frame.
  const flags = meta.flags.map((f) => {
    const el = document.createElement("button");
    el.className = "flag";
    el.dataset.label = "#" + f.n + " " + (f.gap_mm > 0 ? "+" : "") + f.gap_mm.toFixed(1) + " mm";
    el.textContent = f.n;
    el.title = "cluster " + f.n + ": " + f.element + ", largest gap " + el.dataset.label.split(" ").slice(1).join(" ");
    el.addEventListener("click", (ev) => { ev.stopPropagation(); showFlag(f); });
    flagBox.appendChild(el);
    return [f, el];
  });
  function world(p) {
    const [s, c] = [Math.sin(meta.frame.rotation), Math.cos(meta.frame.rotation)], o = meta.frame.origin;
    return [o[0] + c * p[0] - s * p[1], o[1] + s * p[0] + c * p[1], o[2] + p[2]];
  }
  const fmt = (p) => world(p).map((v) => v.toFixed(3)).join(", ");
  function showFlag(f) {
    info.innerHTML = "<b>Cluster " + f.n + "</b> on " + f.element + ": largest gap <b>" + (f.gap_mm > 0 ? "+" : "") + f.gap_mm.toFixed(1) + " mm</b>, mean " + f.mean_mm.toFixed(1) + " mm, " + f.points + " points; at E, N, H " + fmt(f.at);
  }
  function focus(k) {
    const f = meta.flags.find((f) => f.n === k);
    if (!f) return;
    cam.target = f.at.slice();
    cam.dist = Math.min(cam.dist, radius * 0.5);
    showFlag(f);
    draw();
    root.scrollIntoView({ behavior: "auto", block: "center" });
  }
  document.querySelectorAll("a[data-flag]").forEach((a) => a.addEventListener("click", (ev) => { ev.preventDefault(); focus(+a.dataset.flag); }));

  // Drawing, on demand.
  let pending = false;
  function draw() {
    if (pending) return;
    pending = true;
    requestAnimationFrame(frame);
  }
  function frame() {
    pending = false;
    const dpr = window.devicePixelRatio || 1, w = Math.round(canvas.clientWidth * dpr), h = Math.round(canvas.clientHeight * dpr);
    if (canvas.width !== w || canvas.height !== h) { canvas.width = w; canvas.height = h; }
    gl.viewport(0, 0, w, h);
    gl.clearColor(1, 1, 1, 1);
    gl.clear(gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT);
    gl.enable(gl.DEPTH_TEST);
    const m = matrix(), { fw } = axes();
    gl.useProgram(meshProg);
    gl.uniformMatrix4fv(U(meshProg, "mvp"), false, m);
    gl.uniform3fv(U(meshProg, "light"), fw);
    gl.bindVertexArray(meshVao);
    // The model a little behind the points on it, so the scan shows on its surface.
    gl.enable(gl.POLYGON_OFFSET_FILL);
    gl.polygonOffset(2, 4);
    const colours = { girder: [0.78, 0.78, 0.76], pier: [0.72, 0.72, 0.70], foundation: [0.66, 0.66, 0.64], terrain: [0.80, 0.74, 0.62], other: [0.70, 0.68, 0.74] };
    for (const e of meta.elements) {
      if ((state.model >> e.layer) & 1) continue;
      gl.uniform3fv(U(meshProg, "colour"), colours[e.class]);
      gl.drawElements(gl.TRIANGLES, e.count, gl.UNSIGNED_INT, e.first * 4);
    }
    gl.disable(gl.POLYGON_OFFSET_FILL);
    gl.useProgram(pointProg);
    gl.uniformMatrix4fv(U(pointProg, "mvp"), false, m);
    gl.uniform1fv(U(pointProg, "tol"), meta.tolerances_mm.concat([1]));
    gl.uniform1f(U(pointProg, "span"), state.span);
    gl.uniform1i(U(pointProg, "hidden"), state.scan);
    gl.uniform1f(U(pointProg, "size"), 2 * dpr);
    gl.bindVertexArray(pointVao);
    gl.drawArrays(gl.POINTS, 0, n);
    gl.bindVertexArray(null);
    for (const [f, el] of flags) {
      const p = project(m, f.at[0], f.at[1], f.at[2]);
      const on = state.flags && p && p[0] >= 0 && p[1] >= 0 && p[0] <= canvas.clientWidth && p[1] <= canvas.clientHeight;
      el.style.display = on ? "block" : "none";
      if (on) { el.style.left = p[0] + "px"; el.style.top = p[1] + "px"; }
    }
    if (!window.asbuiltViewer.ready) {
      gl.finish();
      window.asbuiltViewer.ready = true;
      window.asbuiltViewer.readyAt = performance.now();
    }
  }

  // Orbit, pan, zoom, pick.
  let drag = null;
  canvas.addEventListener("contextmenu", (ev) => ev.preventDefault());
  canvas.addEventListener("pointerdown", (ev) => {
    drag = { x: ev.clientX, y: ev.clientY, moved: false, pan: ev.button === 2 || ev.shiftKey };
    canvas.setPointerCapture(ev.pointerId);
  });
  canvas.addEventListener("pointermove", (ev) => {
    if (!drag) return;
    const dx = ev.clientX - drag.x, dy = ev.clientY - drag.y;
    if (Math.abs(dx) + Math.abs(dy) > 2) drag.moved = true;
    drag.x = ev.clientX;
    drag.y = ev.clientY;
    if (drag.pan) {
      const { r, u } = axes(), k = cam.dist * 0.0015;
      for (let a = 0; a < 3; a++) cam.target[a] += (-dx * r[a] + dy * u[a]) * k;
    } else {
      cam.yaw -= dx * 0.006;
      cam.pitch = Math.max(-1.55, Math.min(1.55, cam.pitch + dy * 0.006));
    }
    draw();
  });
  canvas.addEventListener("pointerup", (ev) => {
    if (drag && !drag.moved) pick(ev.offsetX, ev.offsetY);
    drag = null;
  });
  canvas.addEventListener("wheel", (ev) => {
    ev.preventDefault();
    cam.dist = Math.max(0.5, Math.min(radius * 20, cam.dist * Math.exp(ev.deltaY * 0.001)));
    draw();
  }, { passive: false });
  function pick(x, y) {
    const m = matrix();
    let best = -1, bestD = 36, bestW = Infinity;
    for (let i = 0; i < n; i++) {
      if ((state.scan >> layer[i]) & 1) continue;
      const p = project(m, points[3 * i], points[3 * i + 1], points[3 * i + 2]);
      if (!p) continue;
      const d2 = (p[0] - x) ** 2 + (p[1] - y) ** 2;
      if (d2 < bestD || (d2 < 36 && d2 === bestD && p[2] < bestW)) { best = i; bestD = d2; bestW = p[2]; }
    }
    if (best < 0) { info.textContent = "No point there."; return; }
    const e = meta.elements[element[best]];
    const dev = deviation[best];
    info.innerHTML = "<b>" + (dev > 0 ? "+" : "") + dev.toFixed(1) + " mm</b> from " + e.name + " (" + e.id + ", " + e.class + ", ±" + meta.tolerances_mm[e.layer] + " mm)" +
      (layer[best] === meta.classes.length ? " — clutter by label" : "") + "; at E, N, H " + fmt([points[3 * best], points[3 * best + 1], points[3 * best + 2]]);
  }

  window.asbuiltViewer = { ready: false, readyAt: null, webgl: true, focus, flags: meta.flags.length, points: n };
  scale();
  new ResizeObserver(draw).observe(canvas);
  view("reset");
})();
