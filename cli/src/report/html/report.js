// The player of the HTML report: reads the run embedded in the element #data, animates the
// mechanism and draws the plots at the same time cursor. No network, no libraries.
//
// URL parameters (for links and for the browser test): t=SECONDS starts paused at that time,
// play starts playing, speed=X sets the playback speed (1 = real time), clock=tick advances
// the clock by a fixed 40 ms of page time per timer tick (deterministic under a virtual clock),
// window=all|200|20 sets the plots' time window.
(function () {
  "use strict";
  const D = JSON.parse(document.getElementById("data").textContent);

  function bytes(s) {
    const bin = atob(s);
    const u = new Uint8Array(bin.length);
    for (let i = 0; i < bin.length; i++) u[i] = bin.charCodeAt(i);
    return u.buffer;
  }
  const F = D.frames.count;
  const T = new Float64Array(bytes(D.frames.t));
  const X = D.frames.x.map((s) => new Float32Array(bytes(s)));
  const DE = new Float32Array(bytes(D.frames.dE));
  const V = new Float32Array(bytes(D.frames.V));
  const U = D.frames.u.map((s) => new Float32Array(bytes(s)));
  const MODE = new Uint8Array(bytes(D.frames.mode));
  const DR = D.drawing;
  const P = DR ? new Int16Array(bytes(D.frames.points)) : null;
  const EV = D.events;
  const t0 = T[0], t1 = T[F - 1];
  const NC = D.coords.length;
  // The passive angle as plotted: the state's plus whole turns (about the upright, see html.rs).
  const Q2T = new Int8Array(bytes(D.frames.q2_turns));
  const Q2P = X[NC - 1].map((q, i) => q + 2 * Math.PI * Q2T[i]);

  const $ = (id) => document.getElementById(id);
  const params = new URLSearchParams(location.search);
  const clampT = (t) => Math.min(t1, Math.max(t0, t));
  let tNow = params.has("t") ? clampT(Number(params.get("t"))) : t0;
  let playing = params.has("play") && !params.has("t");
  let speed = params.has("speed") ? Number(params.get("speed")) : 1;
  if (!(speed > 0)) speed = 1;
  const tickClock = params.get("clock") === "tick";

  // Last frame at or before t (the page shows recorded states only, never interpolated ones).
  function frameAt(t) {
    if (t <= T[0]) return 0;
    let lo = 0, hi = F - 1;
    while (lo < hi) {
      const mid = (lo + hi + 1) >> 1;
      if (T[mid] <= t) lo = mid; else hi = mid - 1;
    }
    return lo;
  }
  // First event index with EV.t >= t.
  function eventFrom(t) {
    let lo = 0, hi = EV.t.length;
    while (lo < hi) {
      const mid = (lo + hi) >> 1;
      if (EV.t[mid] < t) lo = mid + 1; else hi = mid;
    }
    return lo;
  }

  // ---- view of the mechanism -------------------------------------------------------------
  const canvas = $("mechanism");
  const ctx = canvas.getContext("2d");
  let yaw = 0.6, pitch = 0.35;
  const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
  const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
  const unit = (a) => { const n = Math.hypot(a[0], a[1], a[2]); return [a[0] / n, a[1] / n, a[2] / n]; };
  let h1 = [1, 0, 0], h2 = [0, 0, 1], upv = [0, 1, 0];
  if (DR) {
    upv = unit(DR.up);
    if (DR.dim === 2) {
      h1 = [upv[1], -upv[0], 0];
    } else {
      const a = Math.abs(upv[0]) < 0.9 ? [1, 0, 0] : [0, 1, 0];
      const k = dot(a, upv);
      h1 = unit([a[0] - k * upv[0], a[1] - k * upv[1], a[2] - k * upv[2]]);
      h2 = cross(upv, h1);
    }
  }
  function basis() {
    if (!DR || DR.dim === 2) return { r: h1, s: upv };
    const c = Math.cos(yaw), sn = Math.sin(yaw);
    const r = [c * h1[0] + sn * h2[0], c * h1[1] + sn * h2[1], c * h1[2] + sn * h2[2]];
    const f = [-sn * h1[0] + c * h2[0], -sn * h1[1] + c * h2[1], -sn * h1[2] + c * h2[2]];
    const cp = Math.cos(pitch), sp = Math.sin(pitch);
    return { r, s: [sp * f[0] + cp * upv[0], sp * f[1] + cp * upv[1], sp * f[2] + cp * upv[2]] };
  }
  function pointOf(i, k) {
    const o = (i * DR.points.length + k) * DR.dim;
    return [P[o] * DR.scale, P[o + 1] * DR.scale, DR.dim === 3 ? P[o + 2] * DR.scale : 0];
  }
  // Points that never move (the base and links fixed to it): a segment between two of them
  // is drawn as the base.
  const FIXED = DR ? DR.points.map((_, j) => {
    const o = j * DR.dim, stride = DR.points.length * DR.dim;
    for (let i = 1; i < F; i++) for (let k = 0; k < DR.dim; k++) if (P[i * stride + o + k] !== P[o + k]) return false;
    return true;
  }) : [];
  // A spatial drawing whose every point moves in parallel vertical planes (a URDF's planar
  // chain) is first seen from the side: the view turned so that the screen's x lies in the plane.
  if (DR && DR.dim === 3) {
    const n = DR.points.length, mean = DR.points.map(() => [0, 0, 0]);
    for (let i = 0; i < F; i++) for (let j = 0; j < n; j++) { const p = pointOf(i, j); for (let k = 0; k < 3; k++) mean[j][k] += p[k] / F; }
    const C = [[0, 0, 0], [0, 0, 0], [0, 0, 0]];
    for (let i = 0; i < F; i++) for (let j = 0; j < n; j++) {
      const p = pointOf(i, j), d = [0, 1, 2].map((k) => p[k] - mean[j][k]);
      for (let a = 0; a < 3; a++) for (let b = 0; b < 3; b++) C[a][b] += d[a] * d[b];
    }
    // The null direction of C (if any) is the largest cross product of two of its rows.
    const cands = [cross(C[0], C[1]), cross(C[0], C[2]), cross(C[1], C[2])];
    const best = cands.reduce((a, b) => (dot(b, b) > dot(a, a) ? b : a));
    const trace = C[0][0] + C[1][1] + C[2][2];
    if (dot(best, best) > 0 && trace > 0) {
      const nv = unit(best);
      const Cn = [0, 1, 2].map((a) => dot(C[a], nv));
      if (dot(Cn, nv) < 1e-6 * trace && Math.abs(dot(nv, upv)) < 0.1) {
        const y0 = Math.atan2(-dot(h1, nv), dot(h2, nv));
        const d = (y) => Math.abs(Math.atan2(Math.sin(y - yaw), Math.cos(y - yaw)));
        yaw = d(y0) <= d(y0 + Math.PI) ? y0 : y0 + Math.PI;
        pitch = 0.15;
      }
    }
  }
  const lo = DR ? DR.min : [0, 0, 0], hi = DR ? DR.max : [0, 0, 0];
  const centre = [0, 1, 2].map((k) => (lo[k] + hi[k]) / 2);
  const radius = Math.max(1e-9, Math.hypot(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]) / 2);

  function sizeCanvas(c) {
    const r = window.devicePixelRatio || 1;
    const w = Math.round(c.clientWidth * r), h = Math.round(c.clientHeight * r);
    if (c.width !== w || c.height !== h) { c.width = w; c.height = h; return true; }
    return false;
  }

  function drawMechanism(i) {
    sizeCanvas(canvas);
    const W = canvas.width, H = canvas.height, dpr = window.devicePixelRatio || 1;
    ctx.setTransform(1, 0, 0, 1, 0, 0);
    ctx.clearRect(0, 0, W, H);
    if (!DR) return;
    const { r, s } = basis();
    let cx, cy, k;
    if (DR.dim === 2) {
      const xs = [lo, hi].map((p) => dot(p, r)), ys = [lo, hi].map((p) => dot(p, s));
      const w = Math.abs(xs[1] - xs[0]), h = Math.abs(ys[1] - ys[0]);
      k = 0.88 * Math.min(W / Math.max(w, 1e-9), H / Math.max(h, 1e-9));
      cx = (xs[0] + xs[1]) / 2; cy = (ys[0] + ys[1]) / 2;
    } else {
      k = 0.9 * Math.min(W, H) / (2 * radius);
      cx = dot(centre, r); cy = dot(centre, s);
    }
    const scr = (p) => [W / 2 + k * (dot(p, r) - cx), H / 2 - k * (dot(p, s) - cy)];
    // Reference: the horizontal through the base (planar) or a grid on the ground plane.
    ctx.lineWidth = dpr;
    ctx.strokeStyle = "#e3e7ec";
    if (DR.dim === 2) {
      const a = scr([-10 * radius * h1[0], -10 * radius * h1[1], 0]);
      const b = scr([10 * radius * h1[0], 10 * radius * h1[1], 0]);
      ctx.beginPath(); ctx.moveTo(a[0], a[1]); ctx.lineTo(b[0], b[1]); ctx.stroke();
    } else {
      const n = 4, step = radius / 2;
      for (let g = -n; g <= n; g++) {
        const line = (u, v) => {
          const p = [0, 1, 2].map((j) => g * step * u[j] - n * step * v[j]);
          const q = [0, 1, 2].map((j) => g * step * u[j] + n * step * v[j]);
          const A = scr(p), B = scr(q);
          ctx.beginPath(); ctx.moveTo(A[0], A[1]); ctx.lineTo(B[0], B[1]); ctx.stroke();
        };
        line(h1, h2); line(h2, h1);
      }
      // World axes at the origin.
      const axes = [[1, 0, 0], [0, 1, 0], [0, 0, 1]], names = ["x", "y", "z"], cols = ["#c0392b", "#27ae60", "#2c6fbb"];
      const o = scr([0, 0, 0]);
      ctx.font = `${11 * dpr}px sans-serif`;
      axes.forEach((a, j) => {
        const e = scr(a.map((v) => v * radius * 0.25));
        ctx.strokeStyle = cols[j]; ctx.fillStyle = cols[j];
        ctx.beginPath(); ctx.moveTo(o[0], o[1]); ctx.lineTo(e[0], e[1]); ctx.stroke();
        ctx.fillText(names[j], e[0] + 3 * dpr, e[1] - 3 * dpr);
      });
    }
    const world = DR.points.map((_, j) => pointOf(i, j));
    const pts = world.map(scr);
    ctx.lineCap = "round";
    for (const [a, b] of DR.segments) {
      const base = FIXED[a] && FIXED[b];
      ctx.strokeStyle = base ? "#8a949e" : "#2b3540";
      ctx.lineWidth = (base ? 9 : 5) * dpr;
      ctx.beginPath(); ctx.moveTo(pts[a][0], pts[a][1]); ctx.lineTo(pts[b][0], pts[b][1]); ctx.stroke();
    }
    // What was drawn, for tests and tools: the points in the world (m) and on the canvas (CSS px).
    canvas.dataset.world = world.map((p) => p.map((v) => v.toPrecision(7)).join(" ")).join(";");
    canvas.dataset.screen = pts.map((p) => `${(p[0] / dpr).toFixed(2)} ${(p[1] / dpr).toFixed(2)}`).join(";");
    DR.points.forEach((p, j) => {
      const [x, y] = pts[j];
      ctx.lineWidth = 2 * dpr;
      ctx.beginPath();
      if (p.kind === "base") {
        ctx.fillStyle = "#5c6773";
        ctx.moveTo(x, y); ctx.lineTo(x - 9 * dpr, y + 14 * dpr); ctx.lineTo(x + 9 * dpr, y + 14 * dpr); ctx.closePath(); ctx.fill();
        return;
      }
      const rad = (p.kind === "mass" ? 8 : p.kind === "joint" ? 5 : 3) * dpr;
      ctx.arc(x, y, rad, 0, 2 * Math.PI);
      ctx.fillStyle = p.kind === "mass" ? "#1f6fc5" : "#fff";
      ctx.fill(); ctx.strokeStyle = "#2b3540"; ctx.stroke();
    });
    // Brakings: a ring on each joint a braking stops, fading over about a third of a second
    // of playback (0.1 s of simulated time when paused).
    const w = playing ? 0.35 * speed : 0.1;
    for (let e = eventFrom(tNow - w); e < EV.t.length && EV.t[e] <= tNow; e++) {
      if (!EV.brake[e]) continue;
      const age = (tNow - EV.t[e]) / w;
      for (const c of EV.joints[e]) {
        const at = DR.joints[c];
        if (at === null) continue;
        ctx.strokeStyle = `rgba(224,102,27,${(1 - age).toFixed(3)})`;
        ctx.lineWidth = 4 * dpr;
        ctx.beginPath(); ctx.arc(pts[at][0], pts[at][1], (10 + 16 * age) * dpr, 0, 2 * Math.PI); ctx.stroke();
      }
    }
  }

  if (DR && DR.dim === 3) {
    canvas.classList.add("turnable");
    let drag = null;
    canvas.addEventListener("pointerdown", (e) => { drag = [e.clientX, e.clientY, yaw, pitch]; canvas.setPointerCapture(e.pointerId); });
    canvas.addEventListener("pointermove", (e) => {
      if (!drag) return;
      yaw = drag[2] - (e.clientX - drag[0]) * 0.01;
      pitch = Math.max(-1.5, Math.min(1.5, drag[3] + (e.clientY - drag[1]) * 0.01));
      render(true);
    });
    canvas.addEventListener("pointerup", () => { drag = null; });
  }

  // ---- plots -------------------------------------------------------------------------------
  const MODE_COLOURS = ["#9cc3ea", "#e0661b", "#3a9d5d"];
  const series = [
    { id: "plot-q2", title: `${D.passive} (passive, rad; upright ${D.upright[NC - 1].toFixed(4)}, swinging in [upright - 2pi, upright))`, y: (i) => Q2P[i] },
    { id: "plot-de", title: "E - Edes (J)", y: (i) => DE[i], brakes: true },
    { id: "plot-v", title: "V (log scale)", y: (i) => Math.log10(Math.max(V[i], 1e-12)), log: true, brakes: true },
    { id: "plot-u", title: `torques ${D.coords.slice(0, NC - 1).map((n) => "u_" + n).join(", ")} (N m)`, multi: U },
    { id: "plot-mode", title: `mode: ${D.modes.map((m, k) => m).join(" / ")} (colours), brakings marked`, mode: true, brakes: true },
  ];
  const LINE_COLOURS = ["#1f6fc5", "#c0392b", "#27ae60", "#8e44ad", "#d68910", "#16a085"];
  let cachedWindow = null;
  const caches = new Map();

  function windowRange() {
    const sel = $("window").value;
    if (sel === "all") return [t0, t1];
    const w = Number(sel);
    let a = tNow - w / 2;
    a = Math.max(t0, Math.min(a, t1 - w));
    return [a, Math.min(t1, a + w)];
  }

  function renderPlot(sp, a, b) {
    const c = $(sp.id);
    sizeCanvas(c);
    let off = caches.get(sp.id);
    if (!off) { off = document.createElement("canvas"); caches.set(sp.id, off); }
    off.width = c.width; off.height = c.height;
    const g = off.getContext("2d");
    const W = off.width, H = off.height, dpr = window.devicePixelRatio || 1;
    const L = 48 * dpr, R = 8 * dpr, TOP = 16 * dpr, B = 16 * dpr;
    g.fillStyle = "#fff"; g.fillRect(0, 0, W, H);
    g.font = `${11 * dpr}px sans-serif`;
    g.fillStyle = "#1d232b"; g.fillText(sp.title, L, 12 * dpr);
    const i0 = frameAt(a), i1 = Math.min(F - 1, frameAt(b) + 1);
    const px = (t) => L + (W - L - R) * (t - a) / Math.max(b - a, 1e-12);
    g.fillStyle = "#5c6773";
    g.fillText(`${a.toFixed(2)} s`, L, H - 3 * dpr);
    const endLabel = `${b.toFixed(2)} s`;
    g.fillText(endLabel, W - R - g.measureText(endLabel).width, H - 3 * dpr);
    if (sp.brakes) {
      g.strokeStyle = "rgba(224,102,27,0.35)"; g.lineWidth = dpr;
      for (let e = eventFrom(a); e < EV.t.length && EV.t[e] <= b; e++) {
        if (!EV.brake[e]) continue;
        const x = px(EV.t[e]);
        g.beginPath(); g.moveTo(x, TOP); g.lineTo(x, H - B); g.stroke();
      }
    }
    if (sp.mode) {
      for (let i = i0; i < i1; i++) {
        const xa = px(T[i]), xb = px(T[i + 1]);
        g.fillStyle = MODE_COLOURS[MODE[i]] || "#999";
        g.fillRect(xa, TOP + 8 * dpr, Math.max(xb - xa, dpr), H - TOP - B - 16 * dpr);
      }
      return;
    }
    const ys = sp.multi ? sp.multi.map((col) => (i) => col[i]) : [sp.y];
    let ymin = Infinity, ymax = -Infinity;
    for (const y of ys) for (let i = i0; i <= i1; i++) { const v = y(i); if (v < ymin) ymin = v; if (v > ymax) ymax = v; }
    if (!(ymax > ymin)) { ymin -= 1; ymax += 1; }
    if (sp.log) { ymin = Math.floor(ymin); ymax = Math.ceil(ymax); if (ymax === ymin) ymax += 1; }
    const pad = sp.log ? 0 : 0.06 * (ymax - ymin);
    const y0 = ymin - pad, y1 = ymax + pad;
    const py = (v) => TOP + (H - TOP - B) * (1 - (v - y0) / (y1 - y0));
    g.fillStyle = "#5c6773";
    const fmt = (v) => sp.log ? `1e${v.toFixed(0)}` : (Math.abs(v) >= 100 || (Math.abs(v) < 0.01 && v !== 0) ? v.toExponential(1) : v.toFixed(2));
    g.fillText(fmt(ymax), 2 * dpr, py(ymax) + 4 * dpr);
    g.fillText(fmt(ymin), 2 * dpr, py(ymin));
    if (y0 < 0 && y1 > 0 && !sp.log) {
      g.strokeStyle = "#e3e7ec"; g.beginPath(); g.moveTo(L, py(0)); g.lineTo(W - R, py(0)); g.stroke();
    }
    ys.forEach((y, k) => {
      g.strokeStyle = LINE_COLOURS[k % LINE_COLOURS.length];
      g.lineWidth = 1.2 * dpr;
      g.beginPath();
      // One vertical span per pixel column (min to max), so no extremum is lost.
      let col = -1, mn = 0, mx = 0, first = true;
      const flush = () => {
        if (col < 0) return;
        if (first) { g.moveTo(col, py(mn)); first = false; } else g.lineTo(col, py(mn));
        g.lineTo(col, py(mx));
      };
      for (let i = i0; i <= i1; i++) {
        const x = Math.round(px(T[i])), v = y(i);
        if (x !== col) { flush(); col = x; mn = v; mx = v; } else { if (v < mn) mn = v; if (v > mx) mx = v; }
      }
      flush();
      g.stroke();
    });
  }

  function drawPlots(force) {
    const [a, b] = windowRange();
    const key = `${a}|${b}|${$("window").value}`;
    if (force || key !== cachedWindow) {
      for (const sp of series) renderPlot(sp, a, b);
      cachedWindow = key;
    }
    for (const sp of series) {
      const c = $(sp.id), g = c.getContext("2d"), dpr = window.devicePixelRatio || 1;
      g.drawImage(caches.get(sp.id), 0, 0);
      const L = 48 * dpr, R = 8 * dpr;
      const x = L + (c.width - L - R) * (tNow - a) / Math.max(b - a, 1e-12);
      g.strokeStyle = "#1d232b"; g.lineWidth = 1.5 * dpr;
      g.beginPath(); g.moveTo(x, 14 * dpr); g.lineTo(x, c.height - 14 * dpr); g.stroke();
    }
  }

  // ---- state panel -------------------------------------------------------------------------
  const stateEl = $("state");
  function showState(i) {
    const x = X.map((col) => col[i]);
    const n = NC;
    let rows = "";
    for (let c = 0; c < n; c++) {
      rows += `<tr><td>${D.coords[c]}${c === n - 1 ? " (passive)" : ""}</td><td>${x[c].toPrecision(6)}</td><td>${x[n + c].toPrecision(6)}</td></tr>`;
    }
    $("state-table").innerHTML = `<tr><th>coordinate</th><th>q (rad or m)</th><th>qdot</th></tr>${rows}`;
    $("state-extra").textContent =
      `frame ${i + 1} of ${F} at t = ${T[i].toFixed(6)} s; E - Edes = ${DE[i].toPrecision(6)} J; V = ${V[i].toPrecision(6)}; ` +
      `u = [${U.map((col) => col[i].toPrecision(4)).join(", ")}] N m; mode ${D.modes[MODE[i]]}`;
    stateEl.dataset.t = String(T[i]);
    stateEl.dataset.frame = String(i);
    stateEl.dataset.x = x.map(String).join(",");
    stateEl.dataset.mode = D.modes[MODE[i]];
  }

  // ---- controls and the clock --------------------------------------------------------------
  const slider = $("slider"), playBtn = $("play"), speedSel = $("speed");
  if (![...speedSel.options].some((o) => Number(o.value) === speed)) {
    const o = document.createElement("option"); o.value = String(speed); o.textContent = `${speed}x`; speedSel.appendChild(o);
  }
  speedSel.value = [...speedSel.options].find((o) => Number(o.value) === speed).value;
  if (params.has("window")) $("window").value = params.get("window");
  else $("window").value = t1 - t0 <= 60 ? "all" : "20";

  function render(force) {
    const i = frameAt(tNow);
    drawMechanism(i);
    drawPlots(force);
    showState(i);
    slider.value = String(Math.round(10000 * (tNow - t0) / Math.max(t1 - t0, 1e-12)));
    $("clock").textContent = `t = ${tNow.toFixed(3)} s of ${t1.toFixed(3)} s`;
    playBtn.textContent = playing ? "Pause" : "Play";
  }

  slider.addEventListener("input", () => { tNow = t0 + (t1 - t0) * Number(slider.value) / 10000; render(false); });
  playBtn.addEventListener("click", () => { if (tNow >= t1) tNow = t0; playing = !playing; last = null; render(false); });
  speedSel.addEventListener("change", () => { speed = Number(speedSel.value); });
  $("window").addEventListener("change", () => render(true));
  $("prev").addEventListener("click", () => { playing = false; tNow = T[Math.max(0, frameAt(tNow) - 1)]; render(false); });
  $("next").addEventListener("click", () => { playing = false; tNow = T[Math.min(F - 1, frameAt(tNow) + 1)]; render(false); });
  $("next-brake").addEventListener("click", () => {
    playing = false;
    for (let e = eventFrom(tNow + 1e-12); e < EV.t.length; e++) if (EV.brake[e]) { tNow = EV.t[e]; break; }
    render(false);
  });
  window.addEventListener("resize", () => render(true));

  let last = null;
  function advance(dt) {
    if (!playing) return;
    tNow = clampT(tNow + dt * speed);
    if (tNow >= t1) playing = false;
    render(false);
  }
  if (tickClock) {
    setInterval(() => advance(0.04), 40);
  } else {
    const loop = (now) => {
      if (last !== null) advance(Math.min(0.25, (now - last) / 1000));
      last = now;
      requestAnimationFrame(loop);
    };
    requestAnimationFrame(loop);
  }
  render(true);
  const rect = canvas.getBoundingClientRect();
  document.body.dataset.stage = [rect.left, rect.top, rect.width, rect.height].map((v) => Math.round(v)).join(",");
  document.body.dataset.ready = "1";
})();
