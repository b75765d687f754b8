// Small canvas plots for the job page: line charts (linear or log y) and the heat-map colour
// map. No library: a few hundred points per series, redrawn when data arrive.
(function () {
  'use strict';

  var COLORS = ['#1f77b4', '#d62728', '#2ca02c', '#9467bd', '#ff7f0e', '#17becf'];

  // "Nice" tick values covering [lo, hi] (about n of them).
  function ticks(lo, hi, n) {
    if (!(hi > lo)) { return [lo]; }
    var step = Math.pow(10, Math.floor(Math.log10((hi - lo) / n)));
    var err = (hi - lo) / n / step;
    if (err >= 7.5) { step *= 10; } else if (err >= 3.5) { step *= 5; } else if (err >= 1.5) { step *= 2; }
    var out = [];
    for (var v = Math.ceil(lo / step) * step; v <= hi + step * 1e-9; v += step) { out.push(v); }
    return out;
  }

  function fmt(v) {
    if (v === 0) { return '0'; }
    var a = Math.abs(v);
    if (a >= 1e4 || a < 1e-3) { return v.toExponential(1); }
    return String(Number(v.toPrecision(3)));
  }

  // Draw a line chart. opts: {title, xlabel, ylabel, log, series: [{label, x, y, color,
  // markers, reference}]}. Sets data-points (measured points) and data-reference-points on the
  // canvas, so tests and users can tell an empty plot from a drawn one.
  function line(canvas, opts) {
    var ctx = canvas.getContext('2d');
    var w = canvas.width, h = canvas.height;
    var m = { l: 58, r: 10, t: 22, b: 34 };
    ctx.clearRect(0, 0, w, h);
    ctx.fillStyle = '#fff';
    ctx.fillRect(0, 0, w, h);
    var tr = opts.log ? function (v) { return v > 0 ? Math.log10(v) : NaN; } : function (v) { return v; };
    var x0 = Infinity, x1 = -Infinity, y0 = Infinity, y1 = -Infinity, measured = 0, reference = 0;
    opts.series.forEach(function (s) {
      for (var i = 0; i < s.x.length; i++) {
        var x = s.x[i], y = tr(s.y[i]);
        if (!isFinite(x) || !isFinite(y)) { continue; }
        if (s.reference) { reference++; } else { measured++; }
        x0 = Math.min(x0, x); x1 = Math.max(x1, x); y0 = Math.min(y0, y); y1 = Math.max(y1, y);
      }
    });
    canvas.dataset.points = String(measured);
    canvas.dataset.referencePoints = String(reference);
    ctx.fillStyle = '#222';
    ctx.font = '12px sans-serif';
    ctx.fillText(opts.title || '', m.l, 14);
    if (!(x1 >= x0)) {
      ctx.fillStyle = '#777';
      ctx.fillText('no data yet', m.l + 10, h / 2);
      return;
    }
    if (x1 === x0) { x1 = x0 + 1; }
    if (y1 === y0) { var d = Math.abs(y0) * 0.1 || 1; y0 -= d; y1 += d; }
    var pw = w - m.l - m.r, ph = h - m.t - m.b;
    var px = function (x) { return m.l + (x - x0) / (x1 - x0) * pw; };
    var py = function (y) { return m.t + ph - (y - y0) / (y1 - y0) * ph; };
    // axes and ticks
    ctx.strokeStyle = '#999';
    ctx.lineWidth = 1;
    ctx.strokeRect(m.l, m.t, pw, ph);
    ctx.fillStyle = '#333';
    ctx.font = '11px sans-serif';
    ticks(x0, x1, 5).forEach(function (t) {
      var X = px(t);
      ctx.beginPath(); ctx.moveTo(X, m.t + ph); ctx.lineTo(X, m.t + ph + 4); ctx.stroke();
      ctx.fillText(fmt(t), X - 10, m.t + ph + 15);
    });
    var yt = opts.log
      ? ticks(Math.floor(y0), Math.ceil(y1), Math.min(6, Math.ceil(y1) - Math.floor(y0) + 1)).filter(function (t) { return Math.abs(t - Math.round(t)) < 1e-9 && t >= y0 - 1e-9 && t <= y1 + 1e-9; })
      : ticks(y0, y1, 4);
    // within less than two decades, log ticks fall between powers of ten
    var fine = opts.log && yt.length < 2;
    if (fine) {
      yt = ticks(Math.pow(10, y0), Math.pow(10, y1), 3).filter(function (v) { return v > 0; }).map(Math.log10);
    }
    yt.forEach(function (t) {
      var Y = py(t);
      ctx.beginPath(); ctx.moveTo(m.l - 4, Y); ctx.lineTo(m.l, Y); ctx.stroke();
      ctx.fillText(opts.log ? (fine ? fmt(Math.pow(10, t)) : '1e' + Math.round(t)) : fmt(t), 2, Y + 4);
    });
    ctx.fillText(opts.xlabel || '', m.l + pw / 2 - 10, h - 4);
    // series
    var legendX = m.l + 8;
    opts.series.forEach(function (s, k) {
      var color = s.color || COLORS[k % COLORS.length];
      ctx.strokeStyle = color;
      ctx.fillStyle = color;
      ctx.lineWidth = 1.5;
      ctx.beginPath();
      var pen = false;
      for (var i = 0; i < s.x.length; i++) {
        var x = s.x[i], y = tr(s.y[i]);
        if (!isFinite(x) || !isFinite(y)) { pen = false; continue; }
        var X = px(x), Y = py(y);
        if (s.markers) {
          ctx.fillRect(X - 2.5, Y - 2.5, 5, 5);
        } else if (pen) { ctx.lineTo(X, Y); } else { ctx.moveTo(X, Y); pen = true; }
      }
      if (!s.markers) { ctx.stroke(); }
      ctx.fillRect(legendX, m.t + 6, 10, 3);
      ctx.fillStyle = '#222';
      ctx.fillText(s.label, legendX + 14, m.t + 11);
      legendX += 22 + ctx.measureText(s.label).width;
    });
  }

  // Colour map: a perceptually ordered blue-to-yellow ramp (viridis-like, 5 anchors) for
  // magnitudes, a blue-white-red ramp for signed fields.
  var SEQ = [[68, 1, 84], [59, 82, 139], [33, 145, 140], [94, 201, 98], [253, 231, 37]];
  var DIV = [[33, 102, 172], [146, 197, 222], [247, 247, 247], [244, 165, 130], [178, 24, 43]];
  function ramp(anchors, t) {
    t = Math.min(1, Math.max(0, t)) * (anchors.length - 1);
    var i = Math.min(anchors.length - 2, Math.floor(t)), f = t - i;
    var a = anchors[i], b = anchors[i + 1];
    return [a[0] + (b[0] - a[0]) * f, a[1] + (b[1] - a[1]) * f, a[2] + (b[2] - a[2]) * f];
  }
  // 255-entry lookup table (index = quantised level), signed or not.
  function lut(diverging) {
    var out = [];
    for (var q = 0; q < 255; q++) { out.push(ramp(diverging ? DIV : SEQ, q / 254)); }
    return out;
  }

  window.MlempPlot = { line: line, lut: lut, fmt: fmt };
})();
