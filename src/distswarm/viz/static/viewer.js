/* distswarm viewer (issue 17, item 2): a recorded run, played in the browser.
 *
 * Served (`distswarm view FILE`): the page reads api/meta, then pages through the frames
 * (api/frames, float32 blocks of meta.chunk frames; a few chunks kept). Exported
 * (`--export page.html`): the same meta and frames are embedded in the page.
 * A frame's block: positions (n x 2) then each field of meta.fields (speed, heading), or
 * for bars the m values then the marker cell.
 *
 * The page exposes its state as window.distswarmViewer (the browser tests read it).
 */
(function () {
  "use strict";
  const CFG = window.DISTSWARM || { mode: "embedded" };
  const BASE_FPS = 12;
  const MAX_CHUNKS = 24;
  const DOTS_ABOVE = 3000; // agents drawn as pixels above this count
  const BORN_UP_TO = 20000; // born edges highlighted up to this count
  const EVENT_COLORS = {
    edge_born: "#2ca02c", edge_lost: "#d62728", connectivity_lost: "#9467bd",
    connectivity_regained: "#17becf", disconnected_start: "#9467bd", collision: "#000000",
    failure: "#000000", solve_failed: "#ff7f0e", mode_switch: "#8c564b", backup: "#e377c2",
    avoidance_on: "#bcbd22", avoidance_off: "#7f7f7f", bump: "#ff7f0e",
    goal_reached: "#2ca02c", step_size: "#7f7f7f",
  };
  const AGENT = [31, 119, 180];
  const ROLE_COLORS = { leader: "#d62728", evader: "#1f77b4", pursuer: "#d62728" };
  const PALETTE = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b",
    "#e377c2", "#7f7f7f", "#bcbd22", "#17becf"];

  // ---------------------------------------------------------------- page
  document.body.insertAdjacentHTML("beforeend", `
<header><h1 id="ds-title">distswarm viewer</h1>
  <select id="ds-file" style="display:none" aria-label="run"></select>
  <span id="ds-status">loading…</span></header>
<main>
  <div>
    <div id="ds-stage"><canvas id="ds-view"></canvas><div id="ds-tip"></div>
      <div id="ds-missing"></div></div>
    <div id="ds-controls">
      <button id="ds-play" type="button">▶ play</button>
      <input id="ds-slider" type="range" min="0" max="0" value="0" aria-label="frame">
      <span id="ds-frame">–</span>
      <label>speed <select id="ds-speed">
        <option value="0.25">¼×</option><option value="0.5">½×</option>
        <option value="1" selected>1×</option><option value="2">2×</option>
        <option value="4">4×</option><option value="8">8×</option><option value="16">16×</option>
      </select></label>
      <label><input id="ds-edges" type="checkbox" checked> edges</label>
    </div>
    <canvas id="ds-timeline" title="events: click to jump"></canvas>
  </div>
  <div id="ds-side">
    <div id="ds-metrics"></div>
    <div id="ds-events-box"><b>Events</b> <select id="ds-evkind" aria-label="event kind"></select>
      <ol id="ds-events"></ol></div>
  </div>
</main>`);
  const $ = (id) => document.getElementById(id);
  const canvas = $("ds-view"), ctx = canvas.getContext("2d");
  const tl = $("ds-timeline"), tctx = tl.getContext("2d");

  // ---------------------------------------------------------------- state
  const V = {
    meta: null, file: null, frame: 0, playing: false, speed: 1, edges: true,
    chunks: new Map(), pending: new Map(), plots: [], ready: false, error: null,
    drawn: null, drawnEdges: null, drawnBorn: 0, drawnLost: 0, draws: 0, hover: null, transform: null,
    edgeCache: new Map(),
  };

  function status(text) { $("ds-status").textContent = text; }
  function showMissing(text) {
    const m = $("ds-missing");
    m.textContent = text || "";
    m.style.display = text ? "flex" : "none";
  }

  // ---------------------------------------------------------------- data
  function decodeBase64(text) {
    const bin = atob(text.trim());
    const bytes = new Uint8Array(bin.length);
    for (let i = 0; i < bin.length; i++) bytes[i] = bin.charCodeAt(i);
    return new Float32Array(bytes.buffer);
  }

  function fetchChunk(c) {
    if (V.chunks.has(c)) return Promise.resolve(V.chunks.get(c));
    if (V.pending.has(c)) return V.pending.get(c);
    if (CFG.mode !== "server") return Promise.reject(new Error(`frame chunk ${c} is not in the page`));
    const m = V.meta, start = c * m.chunk;
    const url = `api/frames?file=${encodeURIComponent(V.file)}&start=${start}&count=${m.chunk}`;
    const file = V.file;
    const p = fetch(url).then(async (r) => {
      if (!r.ok) throw new Error(`frames ${start}: HTTP ${r.status} ${await r.text()}`);
      return r.arrayBuffer();
    }).catch((err) => { // said in the page; the next seek asks again
      V.pending.delete(c);
      pause();
      status(`could not fetch frames (${err.message || err}): is distswarm view still running?`);
      throw err;
    }).then((buf) => {
      V.pending.delete(c);
      if (file !== V.file) return null;
      const a = new Float32Array(buf);
      V.chunks.set(c, a);
      while (V.chunks.size > MAX_CHUNKS) {
        const oldest = V.chunks.keys().next().value; // Map keeps insertion order: LRU-ish
        if (oldest === c) break;
        V.chunks.delete(oldest);
      }
      return a;
    });
    V.pending.set(c, p);
    return p;
  }

  function blockNow(k) { // the block of frame k if loaded, else null
    const m = V.meta, c = Math.floor(k / m.chunk), a = V.chunks.get(c);
    if (!a) return null;
    V.chunks.delete(c); V.chunks.set(c, a); // most recently used last
    const o = (k - c * m.chunk) * m.block;
    return a.subarray(o, o + m.block);
  }

  async function block(k) {
    const b = blockNow(k);
    if (b) return b;
    await fetchChunk(Math.floor(k / V.meta.chunk));
    return blockNow(k);
  }

  function field(b, name) { // a per-agent field of a block, or null
    const m = V.meta;
    let o = m.mode === "points" ? 2 * m.width : m.width;
    for (const [k, w] of m.fields) {
      if (k === name) return b.subarray(o, o + w);
      o += w;
    }
    return null;
  }

  // ---------------------------------------------------------------- geometry
  function sdiskEdges(pos, n, s, strict) { // pairs i < j, |x_i - x_j| <= s (< s if strict)
    // A cell list of side s: counting-sorted on a dense grid, else cells sorted by
    // (row, column) with a Map of Maps (exact integer rows and columns, however far apart).
    let x0 = Infinity, y0 = Infinity, x1 = -Infinity, y1 = -Infinity;
    for (let i = 0; i < n; i++) {
      const x = pos[2 * i], y = pos[2 * i + 1];
      if (!(Number.isFinite(x) && Number.isFinite(y))) continue;
      if (x < x0) x0 = x; if (x > x1) x1 = x; if (y < y0) y0 = y; if (y > y1) y1 = y;
    }
    if (!(x1 >= x0)) return new Int32Array(0);
    const inv = 1 / s, nx = Math.floor((x1 - x0) * inv) + 1, ny = Math.floor((y1 - y0) * inv) + 1;
    const cx = new Float64Array(n), cy = new Float64Array(n), live = [];
    for (let i = 0; i < n; i++) {
      const x = pos[2 * i], y = pos[2 * i + 1];
      if (!(Number.isFinite(x) && Number.isFinite(y))) continue;
      cx[i] = Math.floor((x - x0) * inv); cy[i] = Math.floor((y - y0) * inv);
      live.push(i);
    }
    let order, range; // range(gx, gy) -> [from, to) in order, or null
    if (nx * ny <= 4 * n + 1024) {
      const cells = nx * ny, start = new Int32Array(cells + 1);
      for (const i of live) start[cy[i] * nx + cx[i] + 1]++;
      for (let c = 0; c < cells; c++) start[c + 1] += start[c];
      const fill = start.slice(0, cells);
      order = new Int32Array(live.length);
      for (const i of live) order[fill[cy[i] * nx + cx[i]]++] = i;
      range = (gx, gy) => (gx < 0 || gx >= nx || gy < 0 || gy >= ny ? null
        : [start[gy * nx + gx], start[gy * nx + gx + 1]]);
    } else {
      live.sort((a, b) => cy[a] - cy[b] || cx[a] - cx[b]);
      order = Int32Array.from(live);
      const rows = new Map();
      for (let q = 0; q < order.length; q++) {
        const i = order[q];
        let row = rows.get(cy[i]);
        if (!row) { row = new Map(); rows.set(cy[i], row); }
        const r = row.get(cx[i]);
        if (r) r[1] = q + 1; else row.set(cx[i], [q, q + 1]);
      }
      range = (gx, gy) => { const row = rows.get(gy); return row ? row.get(gx) || null : null; };
    }
    let out = new Int32Array(Math.max(64, 8 * n)), m = 0;
    const s2 = s * s;
    const test = (i, j) => {
      const dx = pos[2 * j] - pos[2 * i], dy = pos[2 * j + 1] - pos[2 * i + 1], d2 = dx * dx + dy * dy;
      if (i === j || !(strict ? d2 < s2 : d2 <= s2)) return;
      if (m + 2 > out.length) { const o = new Int32Array(2 * out.length); o.set(out); out = o; }
      if (i < j) { out[m++] = i; out[m++] = j; } else { out[m++] = j; out[m++] = i; }
    };
    const stencil = [[1, 0], [-1, 1], [0, 1], [1, 1]]; // half the neighbours: each pair once
    for (let q = 0; q < order.length; q++) {
      const i = order[q], own = range(cx[i], cy[i]);
      for (let r = q + 1; r < own[1]; r++) test(i, order[r]); // the rest of its own cell
      for (const [ox, oy] of stencil) {
        const nb = range(cx[i] + ox, cy[i] + oy);
        if (nb) for (let r = nb[0]; r < nb[1]; r++) test(i, order[r]);
      }
    }
    return out.slice(0, m);
  }

  function edgesOf(k, pos) {
    const m = V.meta;
    if (!m.s) return null;
    let e = V.edgeCache.get(k);
    if (!e) {
      e = sdiskEdges(pos, m.width, m.s, !!m.strict);
      V.edgeCache.set(k, e);
      if (V.edgeCache.size > 8) V.edgeCache.delete(V.edgeCache.keys().next().value);
    }
    return e;
  }

  function fit() {
    const r = canvas.getBoundingClientRect();
    const W = Math.max(50, Math.round(r.width)), H = Math.max(50, Math.round(r.height));
    if (canvas.width !== W || canvas.height !== H) { canvas.width = W; canvas.height = H; }
    const [x0, x1, y0, y1] = V.meta.bounds;
    const pad = 12, foot = V.meta.mode === "bars" ? 34 : 18; // the caption, the cell labels
    let sx = (W - 2 * pad) / Math.max(x1 - x0, 1e-12), sy = (H - 2 * pad - foot) / Math.max(y1 - y0, 1e-12);
    if (V.meta.mode === "points") sx = sy = Math.min(sx, sy);
    const ox = pad + ((W - 2 * pad) - sx * (x1 - x0)) / 2;
    const oy = pad + foot + ((H - 2 * pad - foot) - sy * (y1 - y0)) / 2;
    V.transform = { x0, y0, sx, sy, ox, oy, W, H };
  }
  function px(x) { const t = V.transform; return t.ox + (x - t.x0) * t.sx; }
  function py(y) { const t = V.transform; return t.H - (t.oy + (y - t.y0) * t.sy); }

  // ---------------------------------------------------------------- drawing
  function drawShapes() {
    for (const sh of V.meta.shapes) {
      if (sh.type === "rect") {
        ctx.fillStyle = "rgba(120,120,120,0.35)";
        ctx.fillRect(px(sh.x), py(sh.y + sh.h), sh.w * V.transform.sx, sh.h * V.transform.sy);
      } else if (sh.type === "circle") {
        ctx.beginPath();
        if (sh.r > 0) {
          ctx.arc(px(sh.x), py(sh.y), sh.r * V.transform.sx, 0, 2 * Math.PI);
          ctx.fillStyle = "rgba(44,160,44,0.2)"; ctx.fill();
        } else {
          ctx.arc(px(sh.x), py(sh.y), 5, 0, 2 * Math.PI);
          ctx.fillStyle = "#000"; ctx.fill();
        }
        if (sh.label) { ctx.fillStyle = "#333"; ctx.fillText(sh.label, px(sh.x) + 6, py(sh.y) - 6); }
      } else if (sh.type === "path") { // a leader's reference path (§5.3)
        ctx.beginPath();
        sh.points.forEach(([x, y], q) => (q ? ctx.lineTo(px(x), py(y)) : ctx.moveTo(px(x), py(y))));
        ctx.strokeStyle = "rgba(214,39,40,0.35)"; ctx.lineWidth = 1; ctx.setLineDash([2, 3]);
        ctx.stroke(); ctx.setLineDash([]);
      }
    }
  }

  function drawPoints(k, b) {
    const m = V.meta, n = m.width, pos = b.subarray(0, 2 * n), t = V.transform;
    drawShapes();
    if (m.trails) {
      for (let i = 0; i < n; i++) {
        ctx.beginPath();
        for (let f = 0; f <= k; f++) {
          const p = m.trails[f][i];
          if (f === 0) ctx.moveTo(px(p[0]), py(p[1])); else ctx.lineTo(px(p[0]), py(p[1]));
        }
        ctx.strokeStyle = PALETTE[i % PALETTE.length]; ctx.lineWidth = 1; ctx.stroke();
      }
    }
    V.drawnEdges = null; V.drawnBorn = 0; V.drawnLost = 0; V.drawnOverlay = null;
    if (m.s && V.edges) {
      const e = edgesOf(k, pos);
      ctx.beginPath();
      for (let q = 0; q < e.length; q += 2) {
        const i = e[q], j = e[q + 1];
        ctx.moveTo(px(pos[2 * i]), py(pos[2 * i + 1])); ctx.lineTo(px(pos[2 * j]), py(pos[2 * j + 1]));
      }
      ctx.strokeStyle = "rgba(110,110,110,0.6)"; ctx.lineWidth = 1; ctx.stroke();
      V.drawnEdges = e;
      const prev = k > 0 && n <= BORN_UP_TO ? blockNow(k - 1) : null;
      if (prev) { // edges born since the frame before in green, lost in red (dashed)
        const was = new Set(), now = new Set(), ep = edgesOf(k - 1, prev.subarray(0, 2 * n));
        for (let q = 0; q < ep.length; q += 2) was.add(ep[q] * n + ep[q + 1]);
        ctx.beginPath();
        for (let q = 0; q < e.length; q += 2) {
          const i = e[q], j = e[q + 1];
          now.add(i * n + j);
          if (was.has(i * n + j)) continue;
          V.drawnBorn++;
          ctx.moveTo(px(pos[2 * i]), py(pos[2 * i + 1])); ctx.lineTo(px(pos[2 * j]), py(pos[2 * j + 1]));
        }
        ctx.strokeStyle = "#2ca02c"; ctx.lineWidth = 2; ctx.stroke();
        ctx.beginPath();
        for (let q = 0; q < ep.length; q += 2) {
          const i = ep[q], j = ep[q + 1];
          if (now.has(i * n + j)) continue;
          V.drawnLost++;
          ctx.moveTo(px(pos[2 * i]), py(pos[2 * i + 1])); ctx.lineTo(px(pos[2 * j]), py(pos[2 * j + 1]));
        }
        ctx.setLineDash([4, 3]); ctx.strokeStyle = "#d62728"; ctx.lineWidth = 1.5; ctx.stroke();
        ctx.setLineDash([]);
      }
    }
    if (m.zone) {
      ctx.beginPath();
      for (let i = 0; i < n; i++) {
        ctx.moveTo(px(pos[2 * i]) + m.zone * t.sx, py(pos[2 * i + 1]));
        ctx.arc(px(pos[2 * i]), py(pos[2 * i + 1]), m.zone * t.sx, 0, 2 * Math.PI);
      }
      ctx.setLineDash([3, 3]); ctx.strokeStyle = "rgba(31,119,180,0.6)"; ctx.stroke(); ctx.setLineDash([]);
    }
    const over = m.overlays ? m.overlays[k] : null;
    V.drawnOverlay = over;
    if (over) { // a leader's reference; B_ep (eq. 3.11) in red, the guard set C (3.16-3.17) dashed
      ctx.lineWidth = 4; ctx.strokeStyle = "rgba(214,39,40,0.85)";
      for (const [x, y, label] of over.points || []) { // a reference point: a cross
        const X = px(x), Y = py(y);
        ctx.beginPath(); ctx.moveTo(X - 6, Y - 6); ctx.lineTo(X + 6, Y + 6);
        ctx.moveTo(X - 6, Y + 6); ctx.lineTo(X + 6, Y - 6);
        ctx.strokeStyle = "#d62728"; ctx.lineWidth = 2; ctx.stroke();
        ctx.fillStyle = "#d62728"; ctx.fillText(label, X + 8, Y + 12);
      }
      for (const [x, y, r, a, c] of over.arcs || []) {
        ctx.beginPath(); ctx.arc(px(x), py(y), r * t.sx, -a, -c, true); ctx.stroke();
      }
      ctx.lineWidth = 1.5; ctx.strokeStyle = "#2ca02c"; ctx.setLineDash([6, 4]);
      for (const line of over.lines || []) {
        ctx.beginPath();
        line.forEach(([x, y], q) => (q ? ctx.lineTo(px(x), py(y)) : ctx.moveTo(px(x), py(y))));
        ctx.stroke();
      }
      ctx.setLineDash([]);
      if (over.arcs && (over.arcs.length || over.lines.length)) {
        ctx.fillStyle = "#d62728"; ctx.fillText("B_ep", 8, 16);
        if (over.lines.length) { ctx.fillStyle = "#2ca02c"; ctx.fillText("guard set C", 44, 16); }
      }
    }
    const heading = field(b, "heading");
    if (n > DOTS_ABOVE) { // pixels: fluid at 1e5 agents
      const img = ctx.getImageData(0, 0, t.W, t.H), d = new Uint32Array(img.data.buffer);
      const colour = (255 << 24) | (AGENT[2] << 16) | (AGENT[1] << 8) | AGENT[0];
      for (let i = 0; i < n; i++) {
        const X = Math.round(px(pos[2 * i])), Y = Math.round(py(pos[2 * i + 1]));
        if (!(X >= 0 && Y >= 0 && X < t.W - 1 && Y < t.H - 1)) continue;
        const o = Y * t.W + X;
        d[o] = colour; d[o + 1] = colour; d[o + t.W] = colour; d[o + t.W + 1] = colour;
      }
      ctx.putImageData(img, 0, 0);
    } else {
      if (heading) { // under the dots: a tick out of each agent
        ctx.beginPath();
        const L = n > 500 ? 6 : 13;
        for (let i = 0; i < n; i++) {
          const X = px(pos[2 * i]), Y = py(pos[2 * i + 1]);
          ctx.moveTo(X, Y); ctx.lineTo(X + L * Math.cos(heading[i]), Y - L * Math.sin(heading[i]));
        }
        ctx.strokeStyle = "#222"; ctx.lineWidth = 1.5; ctx.stroke();
      }
      const r = n > 500 ? 2 : n > 100 ? 3 : 4;
      ctx.beginPath();
      for (let i = 0; i < n; i++) {
        const X = px(pos[2 * i]), Y = py(pos[2 * i + 1]);
        if (!Number.isFinite(X) || !Number.isFinite(Y)) continue;
        ctx.moveTo(X + r, Y); ctx.arc(X, Y, r, 0, 2 * Math.PI);
      }
      ctx.fillStyle = `rgb(${AGENT.join(",")})`; ctx.fill();
    }
    for (const [role, ids] of Object.entries(m.roles)) {
      ctx.fillStyle = ROLE_COLORS[role] || "#000";
      for (const i of ids) {
        ctx.beginPath(); ctx.arc(px(pos[2 * i]), py(pos[2 * i + 1]), 6, 0, 2 * Math.PI); ctx.fill();
        ctx.fillText(role, px(pos[2 * i]) + 8, py(pos[2 * i + 1]) - 8);
      }
    }
    V.drawn = pos;
  }

  function drawBars(k, b) {
    const m = V.meta, w = m.width, vals = b.subarray(0, w), marker = field(b, "marker");
    const t = V.transform;
    ctx.fillStyle = `rgb(${AGENT.join(",")})`;
    for (let c = 0; c < w; c++) ctx.fillRect(px(c - 0.4), py(vals[c]), 0.8 * t.sx, vals[c] * t.sy);
    V.drawnMarker = marker ? Math.round(marker[0]) : null;
    if (marker) {
      const q = Math.round(marker[0]);
      ctx.fillStyle = "#d62728"; ctx.fillRect(px(q - 0.4), py(vals[q]), 0.8 * t.sx, vals[q] * t.sy);
      ctx.fillText("true cell", px(q) - 20, py(vals[q]) - 4);
    }
    if (m.reference) {
      ctx.beginPath();
      m.reference.forEach((v, c) => { ctx.lineTo(px(c - 0.5), py(v)); ctx.lineTo(px(c + 0.5), py(v)); });
      ctx.strokeStyle = "#d62728"; ctx.lineWidth = 1.5; ctx.stroke();
    }
    ctx.strokeStyle = "#999"; ctx.beginPath(); ctx.moveTo(px(-0.5), py(0)); ctx.lineTo(px(w - 0.5), py(0)); ctx.stroke();
    ctx.fillStyle = "#555"; // cells along the bottom, the scale at the left
    const every = Math.max(1, Math.ceil(w / 20));
    for (let c = 0; c < w; c += every) ctx.fillText(String(c), px(c) - 3, py(0) + 12);
    ctx.fillText(`${+m.bounds[3].toPrecision(3)}`, 2, py(m.bounds[3]) + 10);
    ctx.textAlign = "right";
    ctx.fillText(m.kind === "localization" ? "belief δ_k (eq. 6.8) over the cells"
      : "share of agents per cell (π: red line)", t.W - 8, 14);
    ctx.textAlign = "left";
    V.drawn = vals;
  }

  function caption(k) {
    const m = V.meta, t = m.times[k];
    let s = `t = ${+t.toPrecision(4)}   frame ${k + 1}/${m.frames}`;
    if (m.mode === "points") s += `   n = ${m.width.toLocaleString()}`;
    if (V.drawnEdges) s += `   edges ${V.drawnEdges.length / 2}`;
    if (V.drawnBorn || V.drawnLost) s += ` (${V.drawnBorn} born, ${V.drawnLost} lost)`;
    return s;
  }

  function drawFrame(k, b) {
    fit();
    ctx.fillStyle = "#fff"; ctx.fillRect(0, 0, canvas.width, canvas.height);
    ctx.font = "12px system-ui, sans-serif";
    if (V.meta.mode === "points") drawPoints(k, b); else drawBars(k, b);
    ctx.fillStyle = "#222"; ctx.fillText(caption(k), 8, canvas.height - 6);
    V.frame = k; V.draws++;
    $("ds-slider").value = String(k);
    $("ds-frame").textContent = `${k + 1}/${V.meta.frames}  t = ${+V.meta.times[k].toPrecision(4)}`;
    drawTimeline();
    for (const u of V.plots) { // the cursor, and each metric's value at the frame's time
      u.redraw(false, false);
      const s = V.meta.metrics[u.dsName], t = V.meta.times[k];
      let lo = 0, hi = s.t.length - 1;
      while (lo < hi) { const mid = (lo + hi + 1) >> 1; if (s.t[mid] <= t) lo = mid; else hi = mid - 1; }
      const y = s.t.length && s.t[lo] <= t ? s.y[lo] : null;
      u.dsTitle.textContent = y == null ? u.dsName : `${u.dsName}: ${short(y)}`;
    }
    if (CFG.mode === "server" && V.meta.frames > V.meta.chunk) { // prefetch the next chunk
      const c = Math.floor(k / V.meta.chunk) + 1;
      if (c * V.meta.chunk < V.meta.frames) fetchChunk(c).catch(() => {});
    }
  }

  async function seek(k) { // never rejects: a failed fetch is said in the status line
    try { return await seekFrame(k); } catch (err) { return false; }
  }
  async function seekFrame(k) {
    const m = V.meta;
    if (!m || !m.frames) return false;
    k = Math.max(0, Math.min(m.frames - 1, Math.round(k)));
    const b = await block(k);
    if (!b) return false;
    if (m.mode === "points" && m.s && V.edges && k > 0 && m.width <= BORN_UP_TO) await block(k - 1);
    drawFrame(k, blockNow(k));
    return true;
  }

  // ---------------------------------------------------------------- play
  let last = 0, busy = false;
  function tick(now) {
    if (!V.playing) return;
    const step = 1000 / (BASE_FPS * V.speed);
    if (!busy && now - last >= step) {
      const adv = Math.max(1, Math.floor((now - last) / step));
      last = now;
      if (V.frame >= V.meta.frames - 1) { pause(); return; }
      busy = true;
      seek(Math.min(V.meta.frames - 1, V.frame + adv)).finally(() => { busy = false; });
    }
    requestAnimationFrame(tick);
  }
  function play() {
    if (!V.meta || V.meta.frames < 2) return;
    if (V.frame >= V.meta.frames - 1) seek(0);
    V.playing = true; last = performance.now(); $("ds-play").textContent = "❚❚ pause";
    requestAnimationFrame(tick);
  }
  function pause() { V.playing = false; $("ds-play").textContent = "▶ play"; }

  // ---------------------------------------------------------------- timeline and events
  function frameOfTime(t) { // the nearest frame
    const ts = V.meta.times;
    let lo = 0, hi = ts.length - 1;
    while (lo < hi) { const mid = (lo + hi) >> 1; if (ts[mid] < t) lo = mid + 1; else hi = mid; }
    if (lo > 0 && Math.abs(ts[lo - 1] - t) <= Math.abs(ts[lo] - t)) lo--;
    return lo;
  }
  function timeSpan() {
    const ts = V.meta.times;
    if (ts.length) return [ts[0], ts[ts.length - 1]];
    let lo = Infinity, hi = -Infinity;
    for (const s of Object.values(V.meta.metrics)) { lo = Math.min(lo, s.t[0]); hi = Math.max(hi, s.t[s.t.length - 1]); }
    return Number.isFinite(lo) ? [lo, hi] : [0, 1];
  }
  let tlCache = null; // the events drawn once per size (binned per pixel), then copied
  function drawTimeline() {
    const r = tl.getBoundingClientRect();
    const W = Math.max(50, Math.round(r.width)), H = Math.max(10, Math.round(r.height));
    if (tl.width !== W || tl.height !== H) { tl.width = W; tl.height = H; }
    const [a, b] = timeSpan(), X = (t) => 4 + (W - 8) * (t - a) / Math.max(b - a, 1e-300);
    if (!tlCache || tlCache.meta !== V.meta || tlCache.W !== W || tlCache.H !== H) {
      const c = document.createElement("canvas"), g = c.getContext("2d");
      c.width = W; c.height = H;
      g.fillStyle = "#fff"; g.fillRect(0, 0, W, H);
      g.fillStyle = "#ddd"; g.fillRect(4, H / 2 - 1, W - 8, 2);
      const seen = new Set(); // one tick per pixel and kind
      for (const e of V.meta.events) {
        const x = Math.round(X(e.t)), key = `${x}|${e.kind}`;
        if (seen.has(key)) continue;
        seen.add(key);
        g.fillStyle = EVENT_COLORS[e.kind] || "#444";
        g.fillRect(x, 3, 1.5, H - 6);
      }
      tlCache = { meta: V.meta, W, H, canvas: c };
    }
    tctx.drawImage(tlCache.canvas, 0, 0);
    if (V.meta.frames) {
      tctx.fillStyle = "#d62728"; tctx.fillRect(Math.round(X(V.meta.times[V.frame])) - 1, 0, 3, H);
    }
  }
  function listEvents() {
    const ev = V.meta.events, sel = $("ds-evkind"), kinds = {};
    for (const e of ev) kinds[e.kind] = (kinds[e.kind] || 0) + 1;
    sel.replaceChildren(new Option(`all (${ev.length})`, ""),
      ...Object.entries(kinds).map(([k, c]) => new Option(`${k} (${c})`, k)));
    fillEvents();
  }
  function fillEvents() {
    const want = $("ds-evkind").value, ol = $("ds-events");
    const ev = V.meta.events.filter((e) => !want || e.kind === want);
    const shown = ev.slice(0, 1000);
    ol.replaceChildren();
    for (const e of shown) {
      const li = document.createElement("li");
      const who = e.i >= 0 ? (e.j >= 0 ? ` (${e.i}, ${e.j})` : ` (${e.i})`) : "";
      const kind = document.createElement("span");
      kind.className = "ds-kind";
      kind.style.color = EVENT_COLORS[e.kind] || "#444";
      kind.textContent = e.kind;
      li.append(`t = ${+e.t.toPrecision(5)} `, kind, `${who} ${e.message || ""}`);
      li.dataset.frame = String(e.frame);
      li.addEventListener("click", () => { pause(); seek(e.frame); });
      ol.appendChild(li);
    }
    if (ev.length > shown.length) {
      const li = document.createElement("li");
      li.textContent = `… and ${ev.length - shown.length} more (choose a kind above)`;
      ol.appendChild(li);
    }
    if (!ev.length) { const li = document.createElement("li"); li.textContent = "none recorded"; ol.appendChild(li); }
  }

  // ---------------------------------------------------------------- metrics (uPlot)
  function short(v) { // a tick label that fits: 4 significant digits, exponent when large
    if (v == null || !Number.isFinite(v)) return "";
    const a = Math.abs(v);
    if (a !== 0 && (a >= 1e4 || a < 1e-3)) return v.toExponential(1).replace("e+", "e");
    return String(+v.toPrecision(4));
  }
  function ticks(u, splits) { return splits.map(short); }

  function buildPlots() {
    for (const u of V.plots) u.destroy();
    V.plots = [];
    const box = $("ds-metrics");
    box.innerHTML = "";
    const width = Math.max(200, box.clientWidth - 10);
    let c = 0;
    for (const [name, s] of Object.entries(V.meta.metrics)) {
      const div = document.createElement("div");
      div.className = "ds-metric"; div.dataset.metric = name;
      box.appendChild(div);
      const cursorLine = {
        hooks: {
          draw: (u) => {
            if (!V.meta.frames) return;
            const x = u.valToPos(V.meta.times[V.frame], "x", true);
            const g = u.ctx; g.save(); g.strokeStyle = "#d62728"; g.lineWidth = 1.5;
            g.beginPath(); g.moveTo(x, u.bbox.top); g.lineTo(x, u.bbox.top + u.bbox.height); g.stroke(); g.restore();
          },
        },
      };
      const u = new uPlot({
        width, height: 110, title: name, legend: { show: false },
        scales: { x: { time: false } }, cursor: { drag: { x: false, y: false } },
        series: [{}, { label: name, stroke: PALETTE[c++ % PALETTE.length], width: 1.2, spanGaps: false }],
        axes: [{ size: 24, values: ticks }, { size: 54, values: ticks }], plugins: [cursorLine],
      }, [s.t, s.y], div);
      u.over.addEventListener("click", () => {
        if (!V.meta.frames || u.cursor.left == null || u.cursor.left < 0) return;
        pause(); seek(frameOfTime(u.posToVal(u.cursor.left, "x")));
      });
      u.dsName = name;
      u.dsTitle = u.root.querySelector(".u-title");
      V.plots.push(u);
    }
    if (!V.plots.length) box.textContent = "no metrics recorded";
  }

  // ---------------------------------------------------------------- hover
  canvas.addEventListener("mousemove", (ev) => {
    const m = V.meta, tip = $("ds-tip");
    if (!m || m.mode !== "points" || !V.drawn) { tip.style.display = "none"; return; }
    const r = canvas.getBoundingClientRect(), X = ev.clientX - r.left, Y = ev.clientY - r.top;
    const pos = V.drawn, n = m.width;
    let best = -1, bd = 100; // within 10 px
    for (let i = 0; i < n; i++) {
      const dx = px(pos[2 * i]) - X, dy = py(pos[2 * i + 1]) - Y, d = dx * dx + dy * dy;
      if (d < bd) { bd = d; best = i; }
    }
    if (best < 0) { tip.style.display = "none"; V.hover = null; return; }
    let degree = null;
    if (m.s) {
      degree = 0;
      const xi = pos[2 * best], yi = pos[2 * best + 1], s2 = m.s * m.s;
      for (let j = 0; j < n; j++) {
        if (j === best) continue;
        const dx = pos[2 * j] - xi, dy = pos[2 * j + 1] - yi;
        if (dx * dx + dy * dy <= s2) degree++;
      }
    }
    const b = blockNow(V.frame), sp = b ? field(b, "speed") : null;
    const speed = sp ? sp[best] : null;
    V.hover = { id: best, degree, speed };
    tip.textContent = `agent ${best}` + (degree !== null ? ` · degree ${degree}` : "") +
      (speed !== null ? ` · ${m.speed_label} ${+speed.toPrecision(4)}` : "");
    tip.style.left = `${X + 12}px`; tip.style.top = `${Y + 12}px`; tip.style.display = "block";
  });
  canvas.addEventListener("mouseleave", () => { $("ds-tip").style.display = "none"; });

  // ---------------------------------------------------------------- controls
  $("ds-play").addEventListener("click", () => (V.playing ? pause() : play()));
  $("ds-slider").addEventListener("input", (e) => { pause(); seek(+e.target.value); });
  $("ds-speed").addEventListener("change", (e) => { V.speed = +e.target.value; });
  $("ds-edges").addEventListener("change", (e) => { V.edges = e.target.checked; seek(V.frame); });
  $("ds-evkind").addEventListener("change", fillEvents);
  tl.addEventListener("click", (ev) => {
    if (!V.meta || !V.meta.frames) return;
    const r = tl.getBoundingClientRect(), [a, b] = timeSpan();
    const t = a + (b - a) * (ev.clientX - r.left - 4) / Math.max(r.width - 8, 1);
    pause(); seek(frameOfTime(t));
  });
  window.addEventListener("resize", () => { if (V.meta && V.meta.frames) seek(V.frame); });
  document.addEventListener("keydown", (e) => {
    if (!V.meta || e.target.tagName === "SELECT") return;
    if (e.key === " ") { e.preventDefault(); V.playing ? pause() : play(); }
    if (e.key === "ArrowRight") { pause(); seek(V.frame + 1); }
    if (e.key === "ArrowLeft") { pause(); seek(V.frame - 1); }
  });

  // ---------------------------------------------------------------- loading
  async function start(meta, file, all) { // all: every frame, for an exported page
    pause();
    V.meta = meta; V.file = file; V.frame = 0; V.chunks.clear(); V.pending.clear();
    if (all) V.chunks.set(0, all);
    V.edgeCache.clear(); V.drawn = null; V.ready = false; V.error = null;
    document.title = `${meta.title} · distswarm`;
    $("ds-title").textContent = meta.title;
    const sl = $("ds-slider");
    sl.max = String(Math.max(meta.frames - 1, 0)); sl.value = "0";
    $("ds-edges").disabled = !meta.s;
    $("ds-edges").checked = !!meta.s && meta.width <= 20000;
    V.edges = $("ds-edges").checked;
    for (const id of ["ds-play", "ds-slider", "ds-speed"]) $(id).disabled = !meta.frames;
    listEvents();
    buildPlots();
    const dec = meta.decimated_from && meta.decimated_from > meta.frames
      ? ` (of ${meta.decimated_from} recorded)` : "";
    status(`${meta.system} · ${meta.kind} · ${meta.frames} frames${dec} · ${meta.events.length} events`);
    if (meta.missing) {
      showMissing(meta.missing);
      ctx.clearRect(0, 0, canvas.width, canvas.height);
      drawTimeline();
    } else {
      showMissing("");
      await seek(0);
    }
    V.ready = true;
  }

  function fail(text) {
    V.error = text; V.ready = true; V.meta = V.meta || null;
    status("error"); showMissing(text);
  }

  async function load(file) {
    try {
      const r = await fetch(`api/meta?file=${encodeURIComponent(file)}`);
      const body = await r.json().catch(() => ({ error: `HTTP ${r.status}` }));
      if (!r.ok || body.error) { V.meta = null; fail(body.error || `HTTP ${r.status}`); return false; }
      $("ds-file").value = file;
      await start(body, file);
      return true;
    } catch (err) {
      fail(String(err));
      return false;
    }
  }

  async function boot() {
    if (CFG.mode === "embedded") {
      const meta = JSON.parse($("ds-meta").textContent);
      await start(meta, null, meta.frames ? decodeBase64($("ds-frames").textContent) : null);
      return;
    }
    const files = CFG.files || [];
    if (!files.length) { fail("no run files to show"); return; }
    const sel = $("ds-file");
    for (const f of files) sel.appendChild(new Option(f, f)); // text, never markup
    sel.style.display = files.length > 1 ? "" : "none";
    sel.addEventListener("change", () => load(sel.value));
    await load(files[0]);
  }

  // ---------------------------------------------------------------- what the tests read
  window.distswarmViewer = {
    get state() {
      return {
        ready: V.ready, error: V.error, frame: V.frame, playing: V.playing, speed: V.speed,
        edges: V.edges, draws: V.draws, hover: V.hover, file: V.file,
        frames: V.meta ? V.meta.frames : 0, chunksHeld: V.chunks.size,
        edgeCount: V.drawnEdges ? V.drawnEdges.length / 2 : null, born: V.drawnBorn,
        lost: V.drawnLost,
        missing: V.meta ? V.meta.missing : null,
      };
    },
    meta: () => V.meta,
    seek, play, pause, load,
    setSpeed: (x) => { V.speed = +x; $("ds-speed").value = String(x); },
    setEdges: (on) => { V.edges = !!on; $("ds-edges").checked = !!on; return seek(V.frame); },
    drawnValues: () => (V.drawn ? Array.from(V.drawn) : null),
    drawnEdges: () => (V.drawnEdges ? Array.from(V.drawnEdges) : null),
    drawnOverlay: () => V.drawnOverlay || null, // B_ep arcs, guard set, reference point
    drawnMarker: () => (V.drawnMarker === undefined ? null : V.drawnMarker), // bars: true cell
    toScreen: (x, y) => [px(x), py(y)],
    screenOf: (i) => (V.drawn ? [px(V.drawn[2 * i]), py(V.drawn[2 * i + 1])] : null),
    events: () => (V.meta ? V.meta.events : []),
    cursorTime: () => (V.meta && V.meta.frames ? V.meta.times[V.frame] : null),
    async bench(count) { // mean milliseconds to draw a frame already loaded (benchmarks/)
      const m = V.meta, ks = [];
      for (let k = 0; k < Math.min(count, m.frames); k++) { await block(k); ks.push(k); }
      const t0 = performance.now();
      for (const k of ks) drawFrame(k, blockNow(k));
      return (performance.now() - t0) / ks.length;
    },
  };
  boot();
})();
