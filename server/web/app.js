// The mlemp web app: the job list and submit form at `/`, one job at `/jobs/ID` (live field
// heat map from binary websocket frames, diagnostics plots, cancel, downloads, probe plots).
// Talks only to this server's /v1 API; the token (with --token) lives in sessionStorage and
// goes out as the bearer header, and on the websocket as a subprotocol (never in a URL).
(function () {
  'use strict';

  var TOKEN_KEY = 'mlemp.token';
  var FIELD_UNITS = {
    speed: 'speed |u|, L/T', u: 'u, L/T', v: 'v, L/T',
    vorticity: 'vorticity \u03c9, 1/T', p: 'pressure p, M/(L T\u00b2) (density \u00d7 velocity\u00b2)'
  };
  var SIGNED = { u: true, v: true, p: true, vorticity: true, speed: false };
  var FINAL = { succeeded: true, failed: true, cancelled: true };

  function $(id) { return document.getElementById(id); }
  function token() { return sessionStorage.getItem(TOKEN_KEY); }

  // ---- API -----------------------------------------------------------------------------
  function api(path, opts) {
    opts = opts || {};
    var headers = opts.headers || {};
    var t = token();
    if (t) { headers.Authorization = 'Bearer ' + t; }
    opts.headers = headers;
    return fetch(path, opts).then(function (r) {
      if (r.status === 401) {
        showLogin(true);
        var e = new Error('sign in required');
        e.unauthorized = true;
        throw e;
      }
      return r;
    });
  }
  function json(r) {
    return r.json().then(function (body) { return { status: r.status, ok: r.ok, body: body }; });
  }
  function quiet(e) {
    // a 401 is answered by the login form; anything else is shown in the status line
    if (!e.unauthorized) { note(e.message || String(e)); }
  }
  function note(text) {
    var s = $('submit-status') || $('message');
    if (s) { s.textContent = text; }
  }

  // ---- Login -----------------------------------------------------------------------------
  function showLogin(show) {
    $('login').hidden = !show;
    $('logout').hidden = show || !token();
    if (show) { $('token').focus(); }
  }
  $('login').addEventListener('submit', function (e) {
    e.preventDefault();
    sessionStorage.setItem(TOKEN_KEY, $('token').value);
    $('token').value = '';
    location.reload();
  });
  $('logout').addEventListener('click', function () {
    sessionStorage.removeItem(TOKEN_KEY);
    location.reload();
  });
  $('logout').hidden = !token();

  // base64url without padding, as the server's `mlemp.bearer.` subprotocol expects
  function b64url(s) {
    var bytes = new TextEncoder().encode(s), bin = '';
    bytes.forEach(function (b) { bin += String.fromCharCode(b); });
    return btoa(bin).replace(/\+/g, '-').replace(/\//g, '_').replace(/=+$/, '');
  }

  // ---- Home: submit + list ----------------------------------------------------------------
  function pointerOf(path) {
    return '/' + path.split('.').map(function (k) { return k.replace(/~/g, '~0').replace(/\//g, '~1'); }).join('/');
  }

  function addOverride(path, value) {
    var row = document.createElement('div');
    row.className = 'override';
    var n = $('overrides').children.length;
    row.innerHTML =
      '<label>path <input class="ovr-path" name="ovr-path-' + n + '" placeholder="grid.nx"></label>' +
      '<label>value <input class="ovr-value" name="ovr-value-' + n + '" placeholder="64"></label>' +
      '<button type="button" class="ovr-remove">Remove</button>' +
      '<span class="field-error" role="alert"></span>';
    var p = row.querySelector('.ovr-path');
    p.value = path || '';
    row.querySelector('.ovr-value').value = value === undefined ? '' : value;
    var sync = function () { row.dataset.pointer = p.value.trim() ? pointerOf(p.value.trim()) : ''; };
    p.addEventListener('input', sync);
    sync();
    row.querySelector('.ovr-remove').addEventListener('click', function () { row.remove(); });
    $('overrides').appendChild(row);
    return row;
  }

  // --set semantics: the value is JSON when it parses as JSON, else a string.
  function applyOverride(scene, path, text) {
    var value;
    try { value = JSON.parse(text); } catch (e) { value = text; }
    var keys = path.split('.'), node = scene;
    for (var i = 0; i < keys.length - 1; i++) {
      var k = keys[i];
      if (Array.isArray(node) && /^\d+$/.test(k)) { k = Number(k); }
      if (node[k] === null || typeof node[k] !== 'object') { node[k] = {}; }
      node = node[k];
    }
    var last = keys[keys.length - 1];
    if (Array.isArray(node) && /^\d+$/.test(last)) { last = Number(last); }
    node[last] = value;
  }

  function clearErrors() {
    $('scene-errors').innerHTML = '';
    document.querySelectorAll('.override .field-error').forEach(function (s) { s.textContent = ''; });
    document.querySelectorAll('[aria-invalid]').forEach(function (el) { el.removeAttribute('aria-invalid'); });
  }

  // Each error goes next to the override row whose path names its pointer (or a parent of
  // it); the rest are listed under the scene picker with their pointer.
  function showErrors(errors) {
    var rows = Array.prototype.slice.call(document.querySelectorAll('.override'));
    errors.forEach(function (err) {
      var ptr = err.pointer || '/';
      var row = rows.find(function (r) { return r.dataset.pointer && r.dataset.pointer === ptr; }) ||
        rows.find(function (r) { return r.dataset.pointer && ptr.indexOf(r.dataset.pointer + '/') === 0; });
      if (row) {
        var span = row.querySelector('.field-error');
        span.textContent = (span.textContent ? span.textContent + '; ' : '') + ptr + ': ' + err.message;
        row.querySelector('.ovr-value').setAttribute('aria-invalid', 'true');
      } else {
        var li = document.createElement('li');
        li.dataset.pointer = ptr;
        li.innerHTML = '<code></code> ';
        li.querySelector('code').textContent = ptr;
        li.appendChild(document.createTextNode(err.message));
        $('scene-errors').appendChild(li);
      }
    });
  }

  function readScene() {
    var source = document.querySelector('input[name=source]:checked').value;
    if (source === 'file') {
      var f = $('scene-file').files[0];
      if (!f) { return Promise.reject({ pointer: '/', message: 'choose a scene file to upload' }); }
      return f.text().then(function (t) {
        try { return JSON.parse(t); } catch (e) {
          return Promise.reject({ pointer: '/', message: f.name + ' is not JSON: ' + e.message });
        }
      });
    }
    return fetch('/cases/' + encodeURIComponent($('case').value)).then(function (r) { return r.json(); });
  }

  function submit(e) {
    e.preventDefault();
    clearErrors();
    $('submit-status').textContent = 'submitting\u2026';
    readScene().then(function (scene) {
      document.querySelectorAll('.override').forEach(function (row) {
        var path = row.querySelector('.ovr-path').value.trim();
        if (path) { applyOverride(scene, path, row.querySelector('.ovr-value').value.trim()); }
      });
      return api('/v1/jobs', {
        method: 'POST', headers: { 'Content-Type': 'application/json' }, body: JSON.stringify(scene)
      }).then(json);
    }).then(function (r) {
      if (r.status === 202) {
        location.href = '/jobs/' + encodeURIComponent(r.body.id);
        return;
      }
      $('submit-status').textContent = (r.body && (r.body.detail || r.body.title)) || ('HTTP ' + r.status);
      showErrors((r.body && r.body.errors) || []);
    }).catch(function (err) {
      if (err && err.pointer) {
        $('submit-status').textContent = 'not submitted';
        showErrors([err]);
      } else { quiet(err); }
    });
  }

  var cpuCache = {};
  function cpuTime(job) {
    if (!FINAL[job.status]) { return '\u2014'; }
    if (cpuCache[job.id] === undefined) {
      cpuCache[job.id] = null;
      api(job.links.result).then(json).then(function (r) {
        cpuCache[job.id] = r.ok && typeof r.body.cpu_s === 'number' ? r.body.cpu_s.toFixed(1) + ' s' : '\u2014';
      }).catch(function () { cpuCache[job.id] = '\u2014'; });
    }
    return cpuCache[job.id] || '\u2026';
  }

  // Update the table in place (rows keyed by job id), so focus and selection survive the
  // once-a-second refresh.
  function renderList(jobs) {
    var body = $('jobs').querySelector('tbody');
    $('jobs-empty').hidden = jobs.length > 0;
    var keep = {};
    jobs.forEach(function (j, index) {
      keep[j.id] = true;
      var tr = body.querySelector('tr[data-id="' + CSS.escape(j.id) + '"]');
      if (!tr) {
        tr = document.createElement('tr');
        tr.dataset.id = j.id;
        for (var k = 0; k < 6; k++) { tr.appendChild(document.createElement('td')); }
        var a = document.createElement('a');
        a.href = '/jobs/' + encodeURIComponent(j.id);
        a.textContent = j.id;
        tr.children[0].appendChild(a);
      }
      if (body.children[index] !== tr) { body.insertBefore(tr, body.children[index] || null); }
      tr.dataset.status = j.status;
      var cells = [j.name, j.status, (100 * j.progress.fraction).toFixed(0) + ' %', String(j.progress.step), cpuTime(j)];
      cells.forEach(function (c, k) {
        var td = tr.children[k + 1];
        if (td.textContent !== c) { td.textContent = c; }
      });
      tr.children[2].className = 'status ' + j.status;
    });
    Array.prototype.slice.call(body.children).forEach(function (tr) {
      if (!keep[tr.dataset.id]) { tr.remove(); }
    });
  }

  function home() {
    $('home').hidden = false;
    fetch('/cases').then(function (r) { return r.json(); }).then(function (cases) {
      var sel = $('case');
      cases.forEach(function (c) {
        var o = document.createElement('option');
        o.value = c.name;
        o.textContent = c.name;
        o.dataset.description = c.description;
        sel.appendChild(o);
      });
      if (cases.some(function (c) { return c.name === 'cavity'; })) { sel.value = 'cavity'; }
      var describe = function () {
        var o = sel.selectedOptions[0];
        $('case-description').textContent = o ? o.dataset.description : '';
      };
      sel.addEventListener('change', describe);
      describe();
    }).catch(quiet);
    $('scene-file').addEventListener('change', function () {
      document.querySelector('input[name=source][value=file]').checked = true;
    });
    $('add-override').addEventListener('click', function () { addOverride().querySelector('.ovr-path').focus(); });
    addOverride();
    $('submit-form').addEventListener('submit', submit);
    var refresh = function () {
      api('/v1/jobs?limit=100').then(json).then(function (r) {
        if (r.ok) { renderList(r.body.jobs); }
      }).catch(quiet).then(function () { setTimeout(refresh, 1000); });
    };
    refresh();
  }

  // ---- Job page -----------------------------------------------------------------------------
  var state = { job: null, records: [], ws: null, frame: null, particles: null, final: false };

  function progressLine(job) {
    var p = job.progress;
    var parts = ['step ' + p.step, 't = ' + MlempPlot.fmt(p.t) + ' / ' + MlempPlot.fmt(p.t_end)];
    if (typeof p.eta_s === 'number' && !FINAL[job.status]) { parts.push('ETA ' + Math.round(p.eta_s) + ' s'); }
    parts.push((100 * p.fraction).toFixed(0) + ' %');
    return parts.join(' \u00b7 ');
  }

  // A record moves the step/time line on between state events; the ETA is the page's own
  // estimate from the progress rate it has seen (the server's comes with state events).
  var seen = null;
  function advance(r) {
    var job = state.job;
    if (!job || FINAL[job.status]) { return; }
    var p = job.progress;
    p.step = r.step;
    p.t = r.t;
    if (p.t_end > 0) { p.fraction = Math.min(1, Math.max(0, r.t / p.t_end)); }
    var now = performance.now();
    if (!seen) { seen = { at: now, fraction: p.fraction }; }
    var df = p.fraction - seen.fraction, el = (now - seen.at) / 1000;
    if (df > 0 && el > 1) { p.eta_s = el * (1 - p.fraction) / df; }
    $('progress').textContent = progressLine(job);
  }

  function showJob(job) {
    state.job = job;
    $('job-name').textContent = job.name;
    $('job-id').textContent = job.id;
    document.title = job.name + ' \u2014 mlemp';
    var s = $('status');
    s.textContent = job.status + (job.reason ? ' (' + job.reason + ')' : '') + (job.cancel_requested ? ', cancelling' : '');
    s.className = 'status ' + job.status;
    s.dataset.status = job.status;
    $('progress').textContent = progressLine(job);
    $('message').textContent = job.message || '';
    $('cancel').disabled = !!FINAL[job.status] || job.cancel_requested;
    if (FINAL[job.status] && !state.final) {
      state.final = true;
      finished(job);
    }
  }

  function addRecords(recs) {
    recs.forEach(function (r) {
      var n = state.records.length;
      if (n && state.records[n - 1].step >= r.step) {
        // a resync snapshot repeats records: keep the list ordered by step
        state.records = state.records.filter(function (x) { return x.step < r.step; });
      }
      state.records.push(r);
    });
    drawPlots();
  }

  function col(key) { return state.records.map(function (r) { return r[key] === null || r[key] === undefined ? NaN : r[key]; }); }

  function drawPlots() {
    var t = col('t');
    MlempPlot.line($('plot-residual'), {
      title: 'steady residual max|\u0394u|/dt, L/T\u00b2', xlabel: 't', log: true,
      series: [{ label: 'residual', x: t, y: col('steady_residual') }]
    });
    MlempPlot.line($('plot-energy'), {
      title: 'kinetic energy, L\u00b2 (L/T)\u00b2 per unit density', xlabel: 't',
      series: [{ label: 'E_k', x: t, y: col('kinetic_energy') }]
    });
    MlempPlot.line($('plot-cfl'), {
      title: 'CFL number |u|max dt / h', xlabel: 't',
      series: [{ label: 'CFL', x: t, y: col('cfl') }]
    });
    MlempPlot.line($('plot-div'), {
      title: 'divergence max, 1/T', xlabel: 't', log: true,
      series: [{ label: 'grid', x: t, y: col('div_grid_max') }, { label: 'particles', x: t, y: col('div_particle_max') }]
    });
    // force coefficients: any record keys c_d / c_l / cd / cl (cases with a body)
    var keys = state.records.length ? Object.keys(state.records[state.records.length - 1]).filter(function (k) {
      return /^(c_?d|c_?l)(_|$)/i.test(k);
    }) : [];
    $('plot-forces').hidden = keys.length === 0;
    if (keys.length) {
      MlempPlot.line($('plot-forces'), {
        title: 'force coefficients', xlabel: 't',
        series: keys.map(function (k) { return { label: k, x: t, y: col(k) }; })
      });
    }
  }

  // Decode a binary field frame (layout in docs/live-frames.md).
  function decodeFrame(buf) {
    var dv = new DataView(buf);
    var magic = String.fromCharCode(dv.getUint8(0), dv.getUint8(1), dv.getUint8(2), dv.getUint8(3));
    if (magic !== 'MLF1') { throw new Error('not a field frame: ' + magic); }
    var enc = dv.getUint8(4), len = dv.getUint8(5);
    var f = {
      step: Number(dv.getBigUint64(8, true)), t: dv.getFloat64(16, true),
      nx: dv.getUint32(24, true), ny: dv.getUint32(28, true),
      min: dv.getFloat32(32, true), max: dv.getFloat32(36, true),
      dx: dv.getFloat32(40, true), dy: dv.getFloat32(44, true),
      name: new TextDecoder().decode(new Uint8Array(buf, 48, len))
    };
    var off = 48 + Math.ceil(len / 4) * 4, n = f.nx * f.ny;
    if (enc === 1) {
      var q = new Uint8Array(buf, off, n);
      f.value = function (i) { return q[i] === 255 ? NaN : f.min + (f.max - f.min) * q[i] / 254; };
    } else {
      var v = new Float32Array(buf.slice(off, off + 4 * n));
      f.value = function (i) { return v[i]; };
    }
    return f;
  }

  // Colour of value v given the field's range: sequential for speed, diverging (zero white)
  // for signed fields.
  var SEQ_LUT = MlempPlot.lut(false), DIV_LUT = MlempPlot.lut(true);
  function colour(name, v, lo, hi) {
    if (SIGNED[name]) {
      var a = Math.max(Math.abs(lo), Math.abs(hi)) || 1;
      return DIV_LUT[Math.round(127 + 127 * v / a)] || DIV_LUT[127];
    }
    var span = hi - lo || 1;
    return SEQ_LUT[Math.round(254 * (v - lo) / span)] || SEQ_LUT[0];
  }

  var offscreen = document.createElement('canvas');
  function drawFrame(f) {
    state.frame = f;
    var canvas = $('field-canvas');
    offscreen.width = f.nx;
    offscreen.height = f.ny;
    var octx = offscreen.getContext('2d');
    var img = octx.createImageData(f.nx, f.ny);
    for (var j = 0; j < f.ny; j++) {
      for (var i = 0; i < f.nx; i++) {
        var v = f.value(j * f.nx + i);
        var o = 4 * ((f.ny - 1 - j) * f.nx + i); // row 0 is the bottom of the domain
        var c = isNaN(v) ? [96, 96, 96] : colour(f.name, v, f.min, f.max); // solids grey
        img.data[o] = c[0]; img.data[o + 1] = c[1]; img.data[o + 2] = c[2]; img.data[o + 3] = 255;
      }
    }
    octx.putImageData(img, 0, 0);
    // keep the domain's aspect ratio within the canvas' width
    var aspect = (f.ny * f.dy) / (f.nx * f.dx);
    canvas.width = 512;
    canvas.height = Math.max(64, Math.min(1024, Math.round(512 * aspect)));
    var ctx = canvas.getContext('2d');
    ctx.imageSmoothingEnabled = false;
    ctx.drawImage(offscreen, 0, 0, canvas.width, canvas.height);
    if ($('show-particles').checked && state.particles) {
      var p = state.particles, W = f.nx * f.dx, H = f.ny * f.dy;
      ctx.fillStyle = 'rgba(0,0,0,0.55)';
      var stride = Math.max(1, Math.floor(p.n / 20000));
      for (var k = 0; k < p.n; k += stride) {
        ctx.fillRect(p.x[k] / W * canvas.width, canvas.height - p.y[k] / H * canvas.height, 1, 1);
      }
    }
    canvas.dataset.step = String(f.step);
    canvas.dataset.frames = String(Number(canvas.dataset.frames || 0) + 1);
    drawColorbar(f);
    $('frame-info').textContent = f.name + ' at step ' + f.step + ', t = ' + MlempPlot.fmt(f.t) + ' (' + f.nx + '\u00d7' + f.ny + ' cells; grey: solid)';
  }

  function drawColorbar(f) {
    var cb = $('colorbar'), ctx = cb.getContext('2d');
    for (var y = 0; y < cb.height; y++) {
      var v = f.max - (f.max - f.min) * y / (cb.height - 1);
      var c = isFinite(v) ? colour(f.name, v, f.min, f.max) : [96, 96, 96];
      ctx.fillStyle = 'rgb(' + c[0] + ',' + c[1] + ',' + c[2] + ')';
      ctx.fillRect(0, y, cb.width, 1);
    }
    $('cb-max').textContent = MlempPlot.fmt(f.max);
    $('cb-min').textContent = MlempPlot.fmt(f.min);
    $('cb-units').textContent = FIELD_UNITS[f.name] || f.name;
  }

  // NumPy .npy (little-endian float64) -> {shape, data}
  function parseNpy(buf) {
    var dv = new DataView(buf), hlen = dv.getUint16(8, true);
    var header = new TextDecoder().decode(new Uint8Array(buf, 10, hlen));
    var shape = (header.match(/'shape':\s*\(([^)]*)\)/) || [, ''])[1].split(',').filter(function (s) { return s.trim(); }).map(Number);
    return { shape: shape, data: new Float64Array(buf.slice(10 + hlen)) };
  }

  // A finished job: its stored fields come over HTTP (the websocket has closed).
  function loadStoredField() {
    var name = $('field').value, job = state.job;
    api(job.links.fields + '?format=npy&name=' + encodeURIComponent(name)).then(function (r) {
      if (!r.ok) { return null; }
      return r.arrayBuffer();
    }).then(function (buf) {
      if (!buf) { return; }
      var a = parseNpy(buf), lo = Infinity, hi = -Infinity;
      a.data.forEach(function (v) { if (isFinite(v)) { lo = Math.min(lo, v); hi = Math.max(hi, v); } });
      var g = state.frame || {};
      drawFrame({
        name: name, step: job.progress.step, t: job.progress.t, ny: a.shape[0], nx: a.shape[1],
        dx: g.dx || 1, dy: g.dy || 1, min: lo, max: hi, value: function (i) { return a.data[i]; }
      });
    }).catch(quiet);
  }

  function loadParticles() {
    if (!$('show-particles').checked || !state.job) { return; }
    api(state.job.links.particles + '?format=npy').then(function (r) { return r.ok ? r.arrayBuffer() : null; }).then(function (buf) {
      if (!buf) { return; }
      var a = parseNpy(buf), n = a.shape[0], x = new Float64Array(n), y = new Float64Array(n);
      for (var k = 0; k < n; k++) { x[k] = a.data[4 * k]; y[k] = a.data[4 * k + 1]; }
      state.particles = { n: n, x: x, y: y };
      if (state.frame) { drawFrame(state.frame); }
    }).catch(quiet);
  }

  function frameRequest() {
    return { field: $('field').value, encoding: 'u8', every_ms: 500 };
  }

  function connect(id) {
    var proto = location.protocol === 'https:' ? 'wss:' : 'ws:';
    var r = frameRequest();
    var url = proto + '//' + location.host + '/v1/jobs/' + encodeURIComponent(id) +
      '/events?frames=' + r.field + '&encoding=' + r.encoding + '&every_ms=' + r.every_ms;
    var protocols = ['mlemp.v1'];
    if (token()) { protocols.push('mlemp.bearer.' + b64url(token())); }
    var ws = new WebSocket(url, protocols);
    ws.binaryType = 'arraybuffer';
    state.ws = ws;
    ws.onmessage = function (m) {
      if (typeof m.data !== 'string') { drawFrame(decodeFrame(m.data)); return; }
      var e = JSON.parse(m.data);
      if (e.type === 'snapshot') { addRecords(e.recent); showJob(e.job); }
      else if (e.type === 'record') { addRecords([e.record]); advance(e.record); }
      else if (e.type === 'state') { showJob(e.job); }
    };
    ws.onclose = function (e) {
      state.ws = null;
      if (!state.final && e.code !== 1000) {
        // lost (server restart, network): poll the job until it can be watched again
        setTimeout(function () { jobPage(id, true); }, 2000);
      }
    };
  }

  function finished(job) {
    loadStoredField();
    var dl = $('downloads');
    dl.innerHTML = '';
    var links = [['fields.json', job.links.fields + '?format=json'], ['fields.vtk', job.links.fields + '?format=vtk']];
    ['u', 'v', 'p', 'speed', 'vorticity'].forEach(function (n) { links.push([n + '.npy', job.links.fields + '?format=npy&name=' + n]); });
    links.push(['particles.npy', job.links.particles + '?format=npy']);
    links.forEach(function (l) { dl.appendChild(download(l[0], l[1])); });
    api(job.links.files).then(json).then(function (r) {
      var ul = $('run-files');
      ul.innerHTML = '';
      ((r.body && r.body.files) || []).forEach(function (f) {
        ul.appendChild(download('run directory: ' + f, job.links.files + '/' + encodeURIComponent(f)));
      });
    }).catch(quiet);
    if (job.status === 'succeeded') { loadProbes(job); }
  }

  // A download link; with a token the file is fetched with the bearer header and saved from
  // a blob URL (a plain link could not send the header).
  function download(label, href) {
    var li = document.createElement('li'), a = document.createElement('a');
    a.href = href;
    a.textContent = label;
    a.setAttribute('download', label.replace(/^run directory: /, ''));
    if (token()) {
      a.addEventListener('click', function (e) {
        e.preventDefault();
        api(href).then(function (r) { return r.blob(); }).then(function (b) {
          var u = URL.createObjectURL(b), tmp = document.createElement('a');
          tmp.href = u; tmp.download = a.getAttribute('download');
          document.body.appendChild(tmp); tmp.click(); tmp.remove();
          setTimeout(function () { URL.revokeObjectURL(u); }, 1000);
        }).catch(quiet);
      });
    }
    li.appendChild(a);
    return li;
  }

  // Probe profiles of a finished job against the reference of its scene (Ghia et al. 1982
  // for the cavity), as `mlemp-client plot` draws them.
  function loadProbes(job) {
    Promise.all([
      api(job.links.probes).then(json),
      api(job.links.files + '/scene.json').then(json)
    ]).then(function (rs) {
      var probes = rs[0].ok ? rs[0].body : {}, scene = rs[1].ok ? rs[1].body : {};
      var ref = scene.output && scene.output.reference;
      var refp = ref && ref.kind === 'ghia1982'
        ? fetch('/reference/ghia1982/' + ref.re).then(function (r) { return r.ok ? r.json() : null; })
        : Promise.resolve(null);
      return refp.then(function (table) { drawProbes(probes, table); });
    }).catch(quiet);
  }

  function span(a) {
    var f = a.filter(isFinite);
    return f.length ? Math.max.apply(null, f) - Math.min.apply(null, f) : 0;
  }

  function drawProbes(probes, table) {
    var box = $('probes');
    box.innerHTML = '';
    Object.keys(probes).forEach(function (name) {
      var p = probes[name];
      var num = function (a) { return (a || []).map(function (v) { return v === null ? NaN : v; }); };
      var x = num(p.x), y = num(p.y);
      var vertical = span(y) >= span(x);
      var comp = /^u_/.test(name) ? 'u' : /^v_/.test(name) ? 'v' : (vertical ? 'u' : 'v');
      var coord = vertical ? y : x, val = num(p[comp]);
      var series = [{ label: comp + ' (this run)', x: coord, y: val }];
      if (table && table[comp]) {
        series.push({ label: table.label, x: table[comp].coord, y: table[comp].value, markers: true, reference: true, color: '#d62728' });
      }
      var c = document.createElement('canvas');
      c.width = 480; c.height = 260;
      c.className = 'plot probe';
      c.id = 'probe-' + name;
      c.setAttribute('aria-label', 'probe ' + name + ': ' + comp + ' against ' + (vertical ? 'y' : 'x'));
      box.appendChild(c);
      MlempPlot.line(c, { title: name + ': ' + comp + '(' + (vertical ? 'y' : 'x') + ')', xlabel: vertical ? 'y' : 'x', series: series });
    });
    $('probes-section').hidden = Object.keys(probes).length === 0;
  }

  function jobPage(id, reconnect) {
    $('job').hidden = false;
    if (!reconnect) {
      $('cancel').addEventListener('click', function () {
        $('cancel').disabled = true;
        api('/v1/jobs/' + encodeURIComponent(id) + '/cancel', { method: 'POST' }).then(json).then(function (r) {
          if (r.ok) { showJob(r.body); }
        }).catch(quiet);
      });
      $('field').addEventListener('change', function () {
        if (state.ws && state.ws.readyState === WebSocket.OPEN && !state.final) {
          state.ws.send(JSON.stringify({ frames: frameRequest() }));
        } else if (state.final) { loadStoredField(); }
      });
      $('show-particles').addEventListener('change', function () {
        if ($('show-particles').checked) { loadParticles(); } else if (state.frame) { drawFrame(state.frame); }
      });
      setInterval(function () { if (state.job && state.job.status === 'running') { loadParticles(); } }, 3000);
      drawPlots();
    }
    api('/v1/jobs/' + encodeURIComponent(id)).then(json).then(function (r) {
      if (r.status === 404) { $('job-name').textContent = 'No such job'; $('job-id').textContent = id; return; }
      showJob(r.body);
      if (!FINAL[r.body.status]) { connect(id); }
      else {
        api(r.body.links.events.replace(/\/events$/, '/files/diagnostics.csv')).then(function (x) { return x.ok ? x.text() : ''; }).then(loadCsv).catch(quiet);
      }
    }).catch(quiet);
  }

  // diagnostics.csv of a finished job (the records the live page would have plotted)
  function loadCsv(text) {
    var lines = text.trim().split('\n');
    if (lines.length < 2) { return; }
    var head = lines[0].split(',');
    state.records = lines.slice(1).map(function (l) {
      var r = {};
      l.split(',').forEach(function (v, k) { r[head[k]] = v === '' ? NaN : Number(v); });
      return r;
    });
    drawPlots();
  }

  // ---- Route by path ---------------------------------------------------------------------
  var m = location.pathname.match(/^\/jobs\/([^/]+)$/);
  if (m) { jobPage(decodeURIComponent(m[1]), false); } else { home(); }
})();
