(function () {
  'use strict';
  // The zoomable view of one run: tool position and torque, each a min-max band per bucket,
  // redrawn for the visible time range. Drag to zoom into a range, wheel to zoom about the
  // pointer, buttons and keys to zoom and pan. Everything is drawn with DOM calls and
  // textContent: no markup is ever parsed from the data.
  var NS = 'http://www.w3.org/2000/svg';
  var W = 960, H = 260, L = 62, R = 14, T = 30, B = 40;
  var IW = W - L - R, IH = H - T - B;
  var source = document.getElementById('zoom-data');
  if (!source) { return; }
  var data = JSON.parse(source.textContent);
  var b = data.bucket_s, tEnd = data.t_end_s;
  var minSpan = Math.min(tEnd, 4 * b);
  var view = { t0: 0, t1: tEnd };
  var range = document.getElementById('zoom-range');
  var readout = document.getElementById('zoom-readout');

  function el(name, attrs, parent) {
    var e = document.createElementNS(NS, name);
    for (var k in attrs) {
      if (Object.prototype.hasOwnProperty.call(attrs, k)) { e.setAttribute(k, attrs[k]); }
    }
    if (parent) { parent.appendChild(e); }
    return e;
  }
  function text(parent, attrs, content) {
    var e = el('text', attrs, parent);
    e.textContent = content;
    return e;
  }
  function title(parent, content) {
    el('title', {}, parent).textContent = content;
  }
  function clear(e) {
    while (e.firstChild) { e.removeChild(e.firstChild); }
  }
  function r1(v) { return Math.round(v * 10) / 10; }

  // Ticks at 1, 2, 2.5 or 5 times a power of ten covering [lo, hi].
  function ticks(lo, hi, target) {
    var raw = (hi - lo) / target;
    var mag = Math.pow(10, Math.floor(Math.log(raw) / Math.LN10));
    var steps = [1, 2, 2.5, 5, 10], step = 10 * mag;
    for (var i = 0; i < steps.length; i++) {
      if (steps[i] * mag >= raw) { step = steps[i] * mag; break; }
    }
    var digits = 0;
    while (digits < 6 && Math.abs(step * Math.pow(10, digits) - Math.round(step * Math.pow(10, digits))) > 1e-6) {
      digits++;
    }
    return { start: Math.floor(lo / step) * step, end: Math.ceil(hi / step) * step, step: step, digits: digits };
  }
  function label(v, digits) {
    var s = v.toFixed(digits);
    if (/^-0*\.?0*$/.test(s)) { s = s.slice(1); }
    return s.replace('-', '\u2212');
  }

  function x(t) { return L + (t - view.t0) / (view.t1 - view.t0) * IW; }
  function tAt(px) { return view.t0 + (px - L) / IW * (view.t1 - view.t0); }

  // The visible envelope of a signal: steps [x0, x1] with their lo and hi, null for a gap.
  function segments(sig) {
    var n = Math.min(sig.min.length, sig.max.length);
    var span = view.t1 - view.t0;
    var first = Math.max(0, Math.floor(view.t0 / b)), last = Math.min(n - 1, Math.floor(view.t1 / b));
    var out = [];
    var i;
    if (IW * b / span >= 2) {
      for (i = first; i <= last; i++) {
        var lo = sig.min[i], hi = sig.max[i];
        var a = Math.max(i * b, view.t0), z = Math.min((i + 1) * b, view.t1, tEnd);
        // A bucket that starts where the view ends is not in it (but the run's last sample is).
        if (z < a || (z === a && a < tEnd)) { continue; }
        // The last bucket may be one sample at the end: half a unit wide, inside the frame.
        var x1 = Math.min(L + IW, Math.max(x(z), x(a) + 0.5));
        out.push(lo === null || hi === null ? null : { x0: Math.min(x(a), x1 - 0.5), x1: x1, lo: lo, hi: hi });
      }
      return out;
    }
    var cols = Math.round(IW), cw = IW / cols, c, col = [];
    for (c = 0; c < cols; c++) { col.push(undefined); }
    for (i = first; i <= last; i++) {
      var mid = Math.min((i + 0.5) * b, tEnd);
      c = Math.min(cols - 1, Math.max(0, Math.floor((mid - view.t0) / span * cols)));
      if (sig.min[i] === null || sig.max[i] === null) {
        if (col[c] === undefined) { col[c] = null; }
        continue;
      }
      if (!col[c]) {
        col[c] = { lo: sig.min[i], hi: sig.max[i] };
      } else {
        col[c].lo = Math.min(col[c].lo, sig.min[i]);
        col[c].hi = Math.max(col[c].hi, sig.max[i]);
      }
    }
    for (c = 0; c < cols; c++) {
      if (col[c] === undefined) { continue; }
      out.push(col[c] === null ? null : { x0: L + c * cw, x1: L + (c + 1) * cw, lo: col[c].lo, hi: col[c].hi });
    }
    return out;
  }

  function Plot(sig) {
    this.sig = sig;
    this.svg = document.getElementById('zoom-' + sig.key);
    this.drag = null;
  }

  Plot.prototype.draw = function () {
    var svg = this.svg, sig = this.sig, k;
    clear(svg);
    title(svg, sig.title);
    el('rect', { 'class': 'area', x: L, y: T, width: IW, height: IH }, svg);
    var segs = segments(sig);
    var lo = Infinity, hi = -Infinity;
    segs.forEach(function (s) {
      if (s) { lo = Math.min(lo, s.lo); hi = Math.max(hi, s.hi); }
    });
    var empty = !isFinite(lo);
    if (empty) { lo = -1; hi = 1; }
    if (hi - lo < 1e-12) { lo -= Math.max(1e-9, Math.abs(lo) * 1e-3); hi += Math.max(1e-9, Math.abs(hi) * 1e-3); }
    var yt = ticks(lo, hi, 5);
    function y(v) { return T + (yt.end - v) / (yt.end - yt.start) * IH; }
    // The part of the run that is not scored, and the scoring windows.
    if (data.unscored) {
      var g0 = Math.max(view.t0, data.unscored[0]), g1 = Math.min(view.t1, data.unscored[1]);
      if (g1 > g0) {
        var gap = el('rect', { 'class': 'gap', x: r1(x(g0)), y: T, width: r1(x(g1) - x(g0)), height: IH }, svg);
        title(gap, data.unscored[0] + '\u2013' + data.unscored[1] + ' s: not scored');
      }
    }
    // A revealed secret scenario's pauses: quiet time the benchmark's clock does not have.
    (data.pauses || []).forEach(function (p) {
      var p0 = Math.max(view.t0, p[0]), p1 = Math.min(view.t1, p[1]);
      if (p1 > p0) {
        var pause = el('rect', { 'class': 'pause', x: r1(x(p0)), y: T, width: r1(Math.max(0.5, x(p1) - x(p0))), height: IH }, svg);
        title(pause, 'pause ' + p[0].toFixed(4) + '\u2013' + p[1].toFixed(4) + ' s (secret scenario)');
      }
    });
    var windows = el('g', { 'class': 'windows' }, svg);
    data.windows.forEach(function (w) {
      if (w[1] > view.t0 && w[1] < view.t1) {
        el('line', { x1: r1(x(w[1])), x2: r1(x(w[1])), y1: T - 10, y2: T + IH }, windows);
      }
      var a = Math.max(w[1], view.t0), z = Math.min(w[2], view.t1);
      if (z > a && x(z) - x(a) > 14) { text(windows, { x: r1((x(a) + x(z)) / 2), y: T - 3 }, w[0]); }
    });
    var grid = el('g', { 'class': 'grid' }, svg);
    for (k = yt.start; k <= yt.end + yt.step / 2; k += yt.step) {
      el('line', { x1: L, x2: L + IW, y1: r1(y(k)), y2: r1(y(k)) }, grid);
    }
    if (yt.start < 0 && yt.end > 0) { el('line', { 'class': 'zero', x1: L, x2: L + IW, y1: r1(y(0)), y2: r1(y(0)) }, svg); }
    // The band, one outline per stretch without a gap.
    var d = '', i = 0;
    while (i < segs.length) {
      if (!segs[i]) { i++; continue; }
      var j = i, upper = [], lower = [];
      while (j < segs.length && segs[j]) {
        upper.push(r1(segs[j].x0) + ',' + r1(y(segs[j].hi)), r1(segs[j].x1) + ',' + r1(y(segs[j].hi)));
        lower.push(r1(segs[j].x0) + ',' + r1(y(segs[j].lo)), r1(segs[j].x1) + ',' + r1(y(segs[j].lo)));
        j++;
      }
      d += 'M' + upper.join(' ') + ' ' + lower.reverse().join(' ') + 'Z';
      i = j;
    }
    var band = el('g', { 'class': 'band' }, svg);
    title(band, data.run);
    el('path', { d: d, fill: data.color, 'fill-opacity': '0.3', stroke: data.color }, band);
    el('rect', { 'class': 'frame', x: L, y: T, width: IW, height: IH }, svg);
    // Axes.
    var tk = el('g', { 'class': 'ticks' }, svg);
    for (k = yt.start; k <= yt.end + yt.step / 2; k += yt.step) {
      el('line', { x1: L - 4, x2: L, y1: r1(y(k)), y2: r1(y(k)) }, tk);
      text(tk, { 'class': 'y', x: L - 7, y: r1(y(k) + 3.5) }, label(k, yt.digits));
    }
    var xt = ticks(view.t0, view.t1, 8);
    for (k = xt.start; k <= xt.end + xt.step / 2; k += xt.step) {
      if (k < view.t0 - 1e-9 || k > view.t1 + 1e-9) { continue; }
      el('line', { x1: r1(x(k)), x2: r1(x(k)), y1: T + IH, y2: T + IH + 4 }, tk);
      text(tk, { 'class': 'x', x: r1(x(k)), y: T + IH + 15 }, label(k, xt.digits));
    }
    text(svg, { 'class': 'label', x: L + IW / 2, y: H - 6 }, 'time t (s)');
    text(svg, { 'class': 'label', transform: 'translate(14 ' + (T + IH / 2) + ') rotate(-90)' }, sig.label);
    text(svg, { 'class': 'title', x: L, y: 16 }, sig.title + ', ' + data.run + (empty ? ': no values in this range' : ''));
    this.hover = el('line', { 'class': 'hover', x1: -10, x2: -10, y1: T, y2: T + IH }, svg);
    this.select = el('rect', { 'class': 'select', x: 0, y: T, width: 0, height: IH, visibility: 'hidden' }, svg);
    svg.setAttribute('data-t0', String(view.t0));
    svg.setAttribute('data-t1', String(view.t1));
    svg.setAttribute('data-segments', String(segs.filter(Boolean).length));
  };

  var plots = data.signals.map(function (s) { return new Plot(s); }).filter(function (p) { return p.svg; });

  function fmt(t) {
    var span = view.t1 - view.t0;
    return t.toFixed(span < 0.5 ? 4 : span < 5 ? 3 : 2);
  }
  function draw() {
    plots.forEach(function (p) { p.draw(); });
    range.textContent = fmt(view.t0) + '\u2013' + fmt(view.t1) + ' s (' + fmt(view.t1 - view.t0) +
      ' s shown, ' + Math.round(b * 1000) + ' ms per band step)';
    try {
      history.replaceState(null, '', '#t=' + fmt(view.t0) + '-' + fmt(view.t1));
    } catch (e) {
      // Some browsers refuse to change the address of a file: page; the view works without.
    }
  }
  function setView(t0, t1) {
    var span = Math.max(minSpan, Math.min(tEnd, t1 - t0));
    var mid = (t0 + t1) / 2;
    t0 = Math.max(0, Math.min(tEnd - span, mid - span / 2));
    view.t0 = t0;
    view.t1 = Math.min(tEnd, t0 + span);
    draw();
  }
  function zoom(factor, about) {
    var t = about === undefined ? (view.t0 + view.t1) / 2 : about;
    var span = Math.max(minSpan, Math.min(tEnd, (view.t1 - view.t0) * factor));
    var f = (t - view.t0) / (view.t1 - view.t0);
    setView(t - f * span, t - f * span + span);
  }
  function pan(direction) {
    var shift = direction * (view.t1 - view.t0) / 4;
    setView(view.t0 + shift, view.t1 + shift);
  }

  // Where a pointer event is, in the plot's own coordinates.
  function localX(svg, ev) {
    var box = svg.getBoundingClientRect();
    return (ev.clientX - box.left) * W / box.width;
  }
  function bucketText(t) {
    var i = Math.floor(t / b);
    return plots.map(function (p) {
      var lo = p.sig.min[i], hi = p.sig.max[i];
      if (lo === undefined || lo === null || hi === null) { return p.sig.key + ': no value'; }
      return p.sig.key + ' from ' + lo.toPrecision(5) + ' to ' + hi.toPrecision(5) + ' ' + p.sig.unit;
    }).join('; ');
  }

  plots.forEach(function (p) {
    var svg = p.svg;
    svg.addEventListener('mousedown', function (ev) {
      var px = localX(svg, ev);
      if (ev.button !== 0 || px < L || px > L + IW) { return; }
      ev.preventDefault();
      p.drag = px;
    });
    svg.addEventListener('mousemove', function (ev) {
      var px = Math.max(L, Math.min(L + IW, localX(svg, ev)));
      var t = tAt(px);
      plots.forEach(function (q) { q.hover.setAttribute('x1', r1(px)); q.hover.setAttribute('x2', r1(px)); });
      var i = Math.floor(t / b);
      readout.textContent = 't = ' + fmt(t) + ' s, band step ' + (i * b).toFixed(3) + '\u2013' +
        ((i + 1) * b).toFixed(3) + ' s: ' + bucketText(t);
      if (p.drag !== null) {
        p.select.setAttribute('visibility', 'visible');
        p.select.setAttribute('x', r1(Math.min(p.drag, px)));
        p.select.setAttribute('width', r1(Math.abs(px - p.drag)));
      }
    });
    svg.addEventListener('mouseleave', function () {
      plots.forEach(function (q) { q.hover.setAttribute('x1', -10); q.hover.setAttribute('x2', -10); });
    });
    window.addEventListener('mouseup', function (ev) {
      if (p.drag === null) { return; }
      var px = Math.max(L, Math.min(L + IW, localX(svg, ev)));
      var a = p.drag;
      p.drag = null;
      p.select.setAttribute('visibility', 'hidden');
      if (Math.abs(px - a) >= 4) { setView(tAt(Math.min(a, px)), tAt(Math.max(a, px))); }
    });
    svg.addEventListener('wheel', function (ev) {
      var px = localX(svg, ev);
      if (px < L || px > L + IW || ev.deltaY === 0) { return; }
      ev.preventDefault();
      zoom(ev.deltaY < 0 ? 0.8 : 1.25, tAt(px));
    }, { passive: false });
    svg.addEventListener('keydown', function (ev) {
      var keys = { ArrowLeft: function () { pan(-1); }, ArrowRight: function () { pan(1); },
                   '+': function () { zoom(0.5); }, '=': function () { zoom(0.5); },
                   '-': function () { zoom(2); }, '0': function () { setView(0, tEnd); },
                   Home: function () { setView(0, tEnd); } };
      if (keys[ev.key]) { ev.preventDefault(); keys[ev.key](); }
    });
  });

  var controls = document.getElementById('zoom-controls');
  Array.prototype.forEach.call(controls.querySelectorAll('button[data-zoom]'), function (button) {
    button.addEventListener('click', function () {
      var how = button.getAttribute('data-zoom');
      if (how === 'in') { zoom(0.5); } else if (how === 'out') { zoom(2); } else { setView(0, tEnd); }
    });
  });
  Array.prototype.forEach.call(controls.querySelectorAll('button[data-pan]'), function (button) {
    button.addEventListener('click', function () { pan(Number(button.getAttribute('data-pan'))); });
  });
  var windowButtons = document.getElementById('zoom-windows');
  data.windows.forEach(function (w) {
    var button = document.createElement('button');
    button.type = 'button';
    button.textContent = w[0];
    button.title = w[0] + ': ' + w[1] + '\u2013' + w[2] + ' s';
    button.setAttribute('data-window', w[0]);
    button.addEventListener('click', function () { setView(w[1], w[2]); });
    windowButtons.appendChild(button);
  });

  // A range in the address (`#t=5-10.5`) opens there.
  var m = /^#t=(\d+(?:\.\d*)?)-(\d+(?:\.\d*)?)$/.exec(location.hash);
  if (m && Number(m[2]) > Number(m[1])) {
    setView(Number(m[1]), Number(m[2]));
  } else {
    setView(0, tEnd);
  }
  readout.textContent = 'Hover a plot for the band at that time.';
})();
