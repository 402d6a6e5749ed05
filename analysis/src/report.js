// cosim report figures: draws the figures of the JSON in #cosim-data with
// uPlot. Zoom: drag (time) or wheel (time; Alt: y); pan: Shift+drag or the
// middle button; double-click: the whole run. Time figures zoom together
// while #cosim-link is checked (not those with a range of their own, the
// transients). `#t=a,b` in the address opens the linked ones at [a, b] s.
(function () {
  "use strict";
  const D = JSON.parse(document.getElementById("cosim-data").textContent);
  const plots = [];
  let syncing = false;
  const linked = () => { const c = document.getElementById("cosim-link"); return !c || c.checked; };

  // One figure's uPlot data (x first) and series, its tables joined on x.
  function figData(f) {
    const groups = [];
    for (const l of f.lines) {
      let g = groups.find((g) => g.table === l.table);
      if (!g) groups.push((g = { table: l.table, lines: [] }));
      g.lines.push(l);
    }
    const parts = groups.map((g) => {
      const T = D.tables[g.table];
      return [T.x].concat(g.lines.map((l) => T.cols[l.col].map((v) => {
        if (v === null) return null;
        if (l.neg) v = -v;
        if (f.log_y) { v = Math.abs(v); return v > 0 ? v : null; }
        return v;
      })));
    });
    const data = parts.length === 1 ? parts[0] : uPlot.join(parts);
    return { data, lines: groups.flatMap((g) => g.lines) };
  }

  function fmt(v) {
    if (v === null || v === undefined) return "–";
    const a = Math.abs(v);
    if (a !== 0 && (a >= 1e5 || a < 1e-3)) return v.toExponential(3).replace(/\.?0+e/, "e").replace("e+", "e");
    return +v.toPrecision(5) + "";
  }

  // Log-axis ticks and grid at decades only (every other one past 8).
  function decades(u, ai, min, max) {
    const a = Math.ceil(Math.log10(min) - 1e-9), b = Math.floor(Math.log10(max) + 1e-9), out = [];
    const step = Math.max(1, Math.ceil((b - a + 1) / 8));
    for (let d = a; d <= b; d += step) out.push(+("1e" + d));
    if (!out.length) out.push(min, max);
    return out;
  }

  function isTime(f) { return !f.log2_x && !f.bars; }
  // A figure with a range of its own (the transient 0–2 s) zooms alone:
  // it neither follows nor drives the others, so its title stays true.
  function isLinked(f) { return isTime(f) && !f.x_range; }

  function make(el, f) {
    const { data, lines } = figData(f);
    const xs = data[0];
    const full = f.x_range || [xs[0], xs[xs.length - 1]];
    // Before the x scale is first set (the initial draw) the view is the whole run.
    const atFull = (u) => !Number.isFinite(u.scales.x.min) || !Number.isFinite(u.scales.x.max) || Math.abs(u.scales.x.min - full[0]) <= 1e-9 * (full[1] - full[0] || 1) && Math.abs(u.scales.x.max - full[1]) <= 1e-9 * (full[1] - full[0] || 1);
    const yRange = (u, lo, hi) => {
      if (f.y_range && atFull(u)) return f.y_range;
      if (lo === null || hi === null || !isFinite(lo) || !isFinite(hi)) return f.y_range || [0, 1];
      return f.log_y ? uPlot.rangeLog(lo, hi, 10, true) : uPlot.rangeNum(lo, hi, 0.1, true);
    };
    const series = [{ label: f.x_label, value: (u, v) => fmt(v) }].concat(lines.map((l) => ({
      label: l.label, stroke: l.colour, width: 1.5, dash: l.dash ? [6, 4] : undefined, spanGaps: true,
      points: { show: f.bars ? false : undefined }, value: (u, v) => fmt(v),
      paths: f.bars ? uPlot.paths.bars({ size: [0.6, 60] }) : undefined, fill: f.bars ? l.colour + "88" : undefined,
    })));
    const opts = {
      width: Math.max(320, el.clientWidth), height: 380, series,
      scales: {
        x: f.log2_x ? { time: false, distr: 3, log: 2 } : { time: false },
        y: f.log_y ? { distr: 3, log: 10, range: yRange } : { range: yRange },
      },
      axes: [
        { label: f.x_label, values: (u, vs) => vs.map(fmt) },
        f.log_y
          ? { label: f.y_label, size: 70, splits: decades, values: (u, vs) => vs.map(fmt) }
          : { label: f.y_label, size: 70, values: (u, vs) => vs.map(fmt) },
      ],
      cursor: {
        drag: { x: true, y: false, setScale: true },
        // Shift or the middle button pans (below), not the selection zoom.
        bind: { mousedown: (u, t, h) => (e) => { if (e.button === 0 && !e.shiftKey) h(e); return null; } },
      },
      legend: { live: true },
      hooks: {
        drawClear: [(u) => {
          const c = u.ctx;
          c.save();
          c.fillStyle = "rgba(255,0,0,0.12)";
          for (const [a, b] of f.shade) {
            const x0 = Math.max(u.valToPos(a, "x", true), u.bbox.left);
            const x1 = Math.min(u.valToPos(b, "x", true), u.bbox.left + u.bbox.width);
            if (x1 > x0) c.fillRect(x0, u.bbox.top, x1 - x0, u.bbox.height);
          }
          c.restore();
        }],
        setScale: [(u, key) => {
          if (key !== "x" || syncing || !linked() || !isLinked(f)) return;
          const { min, max } = u.scales.x;
          syncing = true;
          for (const p of plots) {
            if (p.u !== u && isLinked(p.f) && (p.u.scales.x.min !== min || p.u.scales.x.max !== max)) p.u.setScale("x", { min, max });
          }
          syncing = false;
        }],
        ready: [(u) => interact(u, f, full)],
      },
    };
    syncing = true;
    const u = new uPlot(opts, data, el);
    if (f.x_range) u.setScale("x", { min: full[0], max: full[1] });
    syncing = false;
    plots.push({ u, f, el, full });
    return u;
  }

  // Wheel zoom, pan, double-click reset.
  function interact(u, f, full) {
    const o = u.over;
    o.addEventListener("wheel", (e) => {
      if (f.log2_x) return;
      e.preventDefault();
      const k = e.deltaY < 0 ? 0.8 : 1.25;
      const r = o.getBoundingClientRect();
      if (e.altKey) {
        const y = u.posToVal(e.clientY - r.top, "y");
        const { min, max } = u.scales.y;
        if (f.log_y) {
          const l = Math.log10(y), a = Math.log10(min), b = Math.log10(max);
          u.setScale("y", { min: 10 ** (l - (l - a) * k), max: 10 ** (l + (b - l) * k) });
        } else {
          u.setScale("y", { min: y - (y - min) * k, max: y + (max - y) * k });
        }
        return;
      }
      const x = u.posToVal(e.clientX - r.left, "x");
      const { min, max } = u.scales.x;
      let a = x - (x - min) * k, b = x + (max - x) * k;
      const span = full[1] - full[0];
      if (b - a >= span) { a = full[0]; b = full[1]; }
      if (a < full[0]) { b += full[0] - a; a = full[0]; }
      if (b > full[1]) { a -= b - full[1]; b = full[1]; }
      u.setScale("x", { min: a, max: b });
    }, { passive: false });
    o.addEventListener("mousedown", (e) => {
      if (f.log2_x || !(e.shiftKey || e.button === 1)) return;
      e.preventDefault();
      const x0 = e.clientX, { min, max } = u.scales.x, per = (max - min) / u.over.clientWidth;
      const move = (m) => {
        let d = -(m.clientX - x0) * per;
        d = Math.max(full[0] - min, Math.min(full[1] - max, d));
        u.setScale("x", { min: min + d, max: max + d });
      };
      const up = () => { document.removeEventListener("mousemove", move); document.removeEventListener("mouseup", up); };
      document.addEventListener("mousemove", move);
      document.addEventListener("mouseup", up);
    });
    o.addEventListener("dblclick", () => {
      if (!f.log2_x) u.setScale("x", { min: full[0], max: full[1] });
    });
  }

  D.figs.forEach((f, i) => make(document.querySelector("#fig" + i + " .plot"), f));

  const m = /#t=([-0-9.e]+),([-0-9.e]+)/.exec(location.hash);
  if (m) {
    const a = +m[1], b = +m[2];
    if (b > a) for (const p of plots) if (isLinked(p.f)) p.u.setScale("x", { min: a, max: b });
  }

  let w = 0;
  window.addEventListener("resize", () => {
    clearTimeout(w);
    w = setTimeout(() => { for (const p of plots) p.u.setSize({ width: Math.max(320, p.el.clientWidth), height: 380 }); }, 100);
  });
})();
