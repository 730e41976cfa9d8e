/* The report's run explorer (ivdc_bench.report.explorer): decodes a run's embedded channels and
   draws its time histories with uPlot on shared, zoomable time axes, a second run overlaid, and the
   phase plane. Deep link: #run=<proc>/<id>&compare=<proc>/<id>&zoom=<t0>,<t1>.
   The element #explorer carries what is drawn (data-state, data-run, data-compare, data-zoom,
   data-series) for a reader's scripts and the browser test. */
(function () {
  "use strict";
  var root = document.getElementById("explorer");
  var dataEl = document.getElementById("explorer-data");
  if (!root || !dataEl) return;
  if (typeof uPlot === "undefined" || typeof DecompressionStream === "undefined") {
    root.setAttribute("data-state", "unsupported");
    var msg = root.querySelector(".explorer-status");
    if (msg) msg.textContent = "This browser cannot draw the explorer (it needs DecompressionStream).";
    return;
  }
  var doc = JSON.parse(dataEl.textContent);
  var byKey = {};
  doc.runs.forEach(function (r) { byKey[r.key] = r; });
  var CH = doc.channels;
  var NAN_CODE = 65535;
  var cache = {};
  var plots = [];
  var syncing = false;
  var drawing = false;
  var state = { run: null, compare: null, zoom: null };

  var selRun = document.getElementById("explorer-run");
  var selCmp = document.getElementById("explorer-compare");
  var chartsEl = document.getElementById("explorer-charts");
  var statusEl = root.querySelector(".explorer-status");

  // ------------------------------------------------------------------ decoding
  function bytesOf(b64) {
    var bin = atob(b64), out = new Uint8Array(bin.length);
    for (var i = 0; i < bin.length; i++) out[i] = bin.charCodeAt(i);
    return out;
  }
  function inflate(bytes) {
    var stream = new Blob([bytes]).stream().pipeThrough(new DecompressionStream("deflate"));
    return new Response(stream).arrayBuffer();
  }
  function decode(rec) {
    if (cache[rec.key]) return Promise.resolve(cache[rec.key]);
    return inflate(bytesOf(rec.blob)).then(function (buf) {
      // Two byte planes: every delta's low byte, then every delta's high byte.
      var bytes = new Uint8Array(buf), n = rec.n, half = bytes.length / 2, out = {};
      rec.keys.forEach(function (k, i) {
        var arr = new Array(n), acc = 0, off = rec.offset[i], step = rec.step[i], base = i * n;
        for (var j = 0; j < n; j++) {
          acc = (acc + bytes[base + j] + (bytes[half + base + j] << 8)) & 0xffff;
          arr[j] = acc === NAN_CODE ? null : off + acc * step;
        }
        out[k] = arr;
      });
      cache[rec.key] = out;
      return out;
    });
  }

  // ------------------------------------------------------------------ panels
  var C = { black: "#333333", blue: "#0072B2", orange: "#E69F00", green: "#009E73", red: "#B00020",
            purple: "#CC79A7", sky: "#56B4E9", vermilion: "#D55E00", grey: "#8a8f94", yellow: "#C9A400" };
  function constant(n, v) { var a = new Array(n); for (var i = 0; i < n; i++) a[i] = v; return a; }
  function negate(a) { return a.map(function (v) { return v === null ? null : -v; }); }

  // Each panel: id, title, unit, and its series as [label, values(data, n) or key, colour, dash].
  function panels(rec) {
    var afs = doc.afs_limit_deg, bb = rec.beta_bound;
    return [
      { id: "handwheel", title: "Handwheel angle", unit: "\u00b0", series: [["hw", C.black]] },
      { id: "road-wheel", title: "Road-wheel angle: driver part + AFS correction", unit: "\u00b0", series: [
        ["rw", C.black], ["drv", C.blue], ["afs", C.vermilion], ["afs_cmd", C.orange, [4, 3]],
        afs ? ["AFS authority +" + afs + "\u00b0", function (d, n) { return constant(n, afs); }, C.red, [2, 3], "drv"] : null,
        afs ? ["AFS authority \u2212" + afs + "\u00b0", function (d, n) { return constant(n, -afs); }, C.red, [2, 3], "drv"] : null] },
      { id: "yaw-rate", title: "Yaw rate \u03c8\u0307", unit: "\u00b0/s", series: [
        ["r", C.blue], ["r_des", C.orange, [5, 3]],
        ["+ bound (eq. 4.6)", function (d) { return d.r_bound; }, C.grey, [2, 3], "r_bound"],
        ["\u2212 bound", function (d) { return d.r_bound ? negate(d.r_bound) : null; }, C.grey, [2, 3], "r_bound"]] },
      { id: "side-slip", title: "Side slip \u03b2", unit: "\u00b0", series: [
        ["beta", C.blue], ["beta_est", C.green, [4, 3]], ["beta_des", C.orange, [5, 3]],
        bb ? ["bound \u00b1" + bb.toFixed(2) + "\u00b0 (eq. 4.7)", function (d, n) { return constant(n, bb); }, C.grey, [2, 3], "beta"] : null,
        bb ? ["\u2212 bound", function (d, n) { return constant(n, -bb); }, C.grey, [2, 3], "beta"] : null] },
      { id: "brakes", title: "Brake torques", unit: "N\u00b7m", series: [
        ["brake_lf", C.blue], ["brake_rf", C.vermilion], ["brake_lr", C.sky], ["brake_rr", C.purple]] },
      { id: "slip-angles", title: "Tire slip angles \u03b1", unit: "\u00b0", series: [
        ["alpha_lf", C.blue], ["alpha_rf", C.vermilion], ["alpha_lr", C.sky], ["alpha_rr", C.purple]] },
      { id: "friction-use", title: "Friction use per axle (|F\u2097| + |F\u1d63|) / (\u03bc (F\u1d69,\u2097 + F\u1d69,\u1d63)), |F| = \u221a(F\u2093\u00b2 + F\u1d67\u00b2) of each tire",
        unit: "\u2013", series: [["mu_front", C.blue], ["mu_rear", C.vermilion],
        ["saturation (1)", function (d, n) { return constant(n, 1); }, C.grey, [2, 3], "mu_front"]] },
      { id: "lateral-acceleration", title: "Lateral acceleration a\u1d67", unit: "g", series: [["ay", C.green]] },
      { id: "speed", title: "Speed v\u2093", unit: "km/h", series: [["speed", C.black]] }
    ];
  }

  function seriesValues(s, d, n) {
    if (typeof s[1] === "function") return s[4] && !d[s[4]] ? null : s[1](d, n);
    return d[s[0]] || null;
  }
  function seriesLabel(s) { return typeof s[1] === "function" ? s[0] : CH[s[0]].label; }
  function colourOf(s) { return typeof s[1] === "function" ? s[2] : s[1]; }
  function dashOf(s) { return typeof s[1] === "function" ? s[3] : s[2]; }

  // The instants of a run as vertical lines on every time axis; labels on the top panel.
  function marksPlugin(marks, labelled) {
    return { hooks: { draw: [function (u) {
      var ctx = u.ctx, pr = uPlot.pxRatio || 1, top = u.bbox.top, h = u.bbox.height;
      ctx.save();
      ctx.font = (10 * pr) + "px sans-serif";
      marks.forEach(function (m) {
        var x = u.valToPos(m[1], "x", true);
        if (!(x >= u.bbox.left && x <= u.bbox.left + u.bbox.width)) return;
        var main = m[0] === "BOS" || m[0] === "COS";
        ctx.strokeStyle = main ? "#555" : (m[0].indexOf("BOS") === 0 ? C.green : C.red);
        ctx.setLineDash(main ? [] : [4 * pr, 3 * pr]);
        ctx.lineWidth = pr;
        ctx.beginPath(); ctx.moveTo(x, top); ctx.lineTo(x, top + h); ctx.stroke();
        if (labelled) {
          ctx.save(); ctx.translate(x - 3 * pr, top + 4 * pr); ctx.rotate(-Math.PI / 2);
          ctx.fillStyle = ctx.strokeStyle; ctx.textAlign = "right"; ctx.textBaseline = "bottom";
          ctx.fillText(m[0], 0, 0); ctx.restore();
        }
      });
      ctx.restore();
    }] } };
  }

  function width() { return Math.max(320, Math.min(chartsEl.clientWidth || 900, 1100)); }

  function syncScale(u, key) {
    if (key !== "x" || syncing) return;
    var min = u.scales.x.min, max = u.scales.x.max;
    if (min == null || max == null) return;
    syncing = true;
    plots.forEach(function (p) {
      if (p !== u && (p.scales.x.min !== min || p.scales.x.max !== max)) p.setScale("x", { min: min, max: max });
    });
    syncing = false;
    root.setAttribute("data-zoom", min.toFixed(3) + "," + max.toFixed(3));
    if (!drawing) { state.zoom = [min, max]; writeHash(); }
  }

  // ------------------------------------------------------------------ drawing
  function draw(a, b, recA, recB) {
    plots.forEach(function (p) { p.destroy(); });
    plots = [];
    chartsEl.textContent = "";
    var n = a.t.length, drawn = {};
    var defs = panels(recA);
    defs.forEach(function (panel, k) {
      var list = panel.series.filter(function (s) { return s && seriesValues(s, a, n); });
      if (!list.length) return;
      var cols = list.map(function (s) { return seriesValues(s, a, n); });
      var ser = [{ label: "t [s]", value: function (u, v) { return v == null ? "\u2013" : v.toFixed(3); } }];
      list.forEach(function (s) {
        ser.push({ label: seriesLabel(s), stroke: colourOf(s), width: 1.4, dash: dashOf(s), spanGaps: false,
                   points: { show: false } });
      });
      var data;
      if (b) {
        var nb = b.t.length, listB = panel.series.filter(function (s) { return s && typeof s[1] !== "function" && b[s[0]]; });
        var dA = [a.t].concat(cols), dB = [b.t].concat(listB.map(function (s) { return seriesValues(s, b, nb); }));
        data = uPlot.join([dA, dB]);
        listB.forEach(function (s) {
          ser.push({ label: seriesLabel(s) + " (compared run)", stroke: colourOf(s), width: 1.2, dash: [1.5, 2.5],
                     alpha: 0.8, spanGaps: true, points: { show: false } });
        });
        // join leaves gaps where the two time bases differ: bridge them
        ser.forEach(function (s, i) { if (i > 0) s.spanGaps = true; });
      } else {
        data = [a.t].concat(cols);
      }
      var div = document.createElement("div");
      div.className = "explorer-panel";
      div.id = "explorer-panel-" + panel.id;
      var h = document.createElement("h4");
      h.textContent = panel.title + " [" + panel.unit + "]";
      div.appendChild(h);
      chartsEl.appendChild(div);
      var opts = {
        width: width(), height: panel.id === "handwheel" ? 200 : 220, series: ser,
        scales: { x: { time: false } },
        axes: [{ label: "time [s]" }, { label: panel.unit, size: 60 }],
        cursor: { sync: { key: "ivdc-explorer" }, drag: { x: true, y: false } },
        legend: { live: true },
        plugins: [marksPlugin(recA.marks || [], plots.length === 0)],
        hooks: { setScale: [syncScale] }
      };
      var u = new uPlot(opts, data, div);
      plots.push(u);
      drawn[panel.id] = list.map(function (s, i) {     // [label, points drawn, min, max]
        var c = 0, lo = Infinity, hi = -Infinity;
        cols[i].forEach(function (v) { if (v !== null && isFinite(v)) { c++; lo = Math.min(lo, v); hi = Math.max(hi, v); } });
        return [seriesLabel(s), c, c ? lo : null, c ? hi : null];
      });
    });
    var phase = phasePlane(a, b, recA);
    if (phase) drawn["phase-plane"] = phase;
    root.setAttribute("data-series", JSON.stringify(drawn));
  }

  // The (beta, beta-dot) phase plane with the stable region |beta_dot / b2 + b1 beta / b2| < 1 (eq. 4.8).
  function phasePlane(a, b, rec) {
    if (!(rec.procedure === "dlc" || rec.procedure === "studies") || !a.beta || !a.beta_rate) return null;
    var sr = doc.stable_region, W = Math.min(width(), 520), H = 360, pr = window.devicePixelRatio || 1;
    var div = document.createElement("div");
    div.className = "explorer-panel";
    div.id = "explorer-panel-phase-plane";
    var h = document.createElement("h4");
    h.textContent = "Phase plane \u03b2 [\u00b0] vs \u03b2\u0307 [\u00b0/s], stable region |\u03b2\u0307/" + sr.b2 + " + " +
      sr.b1 + "\u03b2/" + sr.b2 + "| < 1 (eq. 4.8)";
    div.appendChild(h);
    var cv = document.createElement("canvas");
    cv.width = W * pr; cv.height = H * pr; cv.style.width = W + "px"; cv.style.height = H + "px";
    div.appendChild(cv);
    chartsEl.appendChild(div);
    var runs = [[a, C.blue, []]].concat(b && b.beta && b.beta_rate ? [[b, C.vermilion, [3, 3]]] : []);
    var xs = [], ys = [];
    runs.forEach(function (r) {
      r[0].beta.forEach(function (v, i) { var w = r[0].beta_rate[i]; if (v !== null && w !== null) { xs.push(v); ys.push(w); } });
    });
    if (!xs.length) return null;
    var xmax = Math.max(5, Math.max.apply(null, xs.map(Math.abs))) * 1.1;
    var ymax = Math.max(sr.b2 * 1.2, Math.max.apply(null, ys.map(Math.abs))) * 1.1;
    var L = 55, R = 10, T = 10, B = 35;
    var ctx = cv.getContext("2d");
    ctx.scale(pr, pr);
    function X(v) { return L + (v + xmax) / (2 * xmax) * (W - L - R); }
    function Y(v) { return T + (ymax - v) / (2 * ymax) * (H - T - B); }
    ctx.fillStyle = "rgba(0,158,115,0.10)";
    ctx.beginPath();
    ctx.moveTo(X(-xmax), Y(sr.b2 + sr.b1 * xmax)); ctx.lineTo(X(xmax), Y(sr.b2 - sr.b1 * xmax));
    ctx.lineTo(X(xmax), Y(-sr.b2 - sr.b1 * xmax)); ctx.lineTo(X(-xmax), Y(-sr.b2 + sr.b1 * xmax));
    ctx.closePath();
    ctx.save(); ctx.rect(L, T, W - L - R, H - T - B); ctx.clip(); ctx.fill();
    ctx.strokeStyle = C.green; ctx.lineWidth = 1;
    [sr.b2, -sr.b2].forEach(function (c) {
      ctx.beginPath(); ctx.moveTo(X(-xmax), Y(c + sr.b1 * xmax)); ctx.lineTo(X(xmax), Y(c - sr.b1 * xmax)); ctx.stroke();
    });
    var counts = [];
    runs.forEach(function (r) {
      var d = r[0], c = 0, pen = false;
      ctx.strokeStyle = r[1]; ctx.setLineDash(r[2]); ctx.lineWidth = 1.3; ctx.beginPath();
      d.beta.forEach(function (v, i) {
        var w = d.beta_rate[i];
        if (v === null || w === null) { pen = false; return; }
        c++;
        if (pen) ctx.lineTo(X(v), Y(w)); else ctx.moveTo(X(v), Y(w));
        pen = true;
      });
      ctx.stroke(); counts.push(c);
    });
    ctx.restore();
    ctx.setLineDash([]);
    ctx.strokeStyle = "#888"; ctx.strokeRect(L, T, W - L - R, H - T - B);
    ctx.fillStyle = "#333"; ctx.font = "11px sans-serif"; ctx.textAlign = "center";
    [-1, -0.5, 0, 0.5, 1].forEach(function (f) {
      ctx.fillText((f * xmax).toFixed(1), X(f * xmax), H - B + 14);
      ctx.textAlign = "right"; ctx.fillText((f * ymax).toFixed(0), L - 4, Y(f * ymax) + 4); ctx.textAlign = "center";
    });
    ctx.fillText("side slip \u03b2 [\u00b0]", (L + W - R) / 2, H - 4);
    ctx.save(); ctx.translate(12, (T + H - B) / 2); ctx.rotate(-Math.PI / 2);
    ctx.fillText("side-slip rate \u03b2\u0307 [\u00b0/s]", 0, 0); ctx.restore();
    return [["trajectory", counts[0]]].concat(counts.length > 1 ? [["compared run", counts[1]]] : []);
  }

  // ------------------------------------------------------------------ state and deep links
  function parseHash() {
    var out = {};
    location.hash.replace(/^#/, "").split("&").forEach(function (kv) {
      var i = kv.indexOf("=");
      if (i > 0) out[kv.slice(0, i)] = decodeURIComponent(kv.slice(i + 1));
    });
    return out;
  }
  function writeHash() {
    var parts = ["run=" + encodeURIComponent(state.run)];
    if (state.compare) parts.push("compare=" + encodeURIComponent(state.compare));
    if (state.zoom) parts.push("zoom=" + state.zoom[0].toFixed(3) + "," + state.zoom[1].toFixed(3));
    history.replaceState(null, "", "#" + parts.join("&").replace(/%2F/g, "/"));
  }

  function show(run, compare, zoom, scroll) {
    var recA = byKey[run] || byKey[doc.default];
    var recB = compare && byKey[compare] && compare !== recA.key ? byKey[compare] : null;
    state.run = recA.key; state.compare = recB ? recB.key : null; state.zoom = null;
    selRun.value = recA.key;
    selCmp.value = recB ? recB.key : "";
    root.setAttribute("data-state", "loading");
    if (statusEl) statusEl.textContent = "decoding " + recA.title + "\u2026";
    return Promise.all([decode(recA), recB ? decode(recB) : null]).then(function (d) {
      drawing = true;
      draw(d[0], d[1], recA, recB);
      drawing = false;
      var t = d[0].t;
      root.setAttribute("data-zoom", t[0].toFixed(3) + "," + t[t.length - 1].toFixed(3));
      return new Promise(function (resolve) { setTimeout(resolve, 0); });   // uPlot commits in a microtask
    }).then(function () {
      if (zoom && zoom.length === 2 && zoom[1] > zoom[0] && plots.length) plots[0].setScale("x", { min: zoom[0], max: zoom[1] });
      var title = document.getElementById("explorer-title");
      if (title) title.textContent = recA.title + (recB ? "  \u2014 compared with " + recB.title : "");
      if (statusEl) statusEl.textContent = "Drag on a chart to zoom the time axes (all panels follow); double-click to reset.";
      root.setAttribute("data-run", recA.key);
      root.setAttribute("data-compare", recB ? recB.key : "");
      root.setAttribute("data-state", "drawn");
      if (scroll) root.scrollIntoView();
    }).catch(function (e) {
      root.setAttribute("data-state", "error");
      if (statusEl) statusEl.textContent = "cannot draw the run: " + e;
    });
  }

  function fromHash(scroll) {
    var h = parseHash();
    var zoom = h.zoom ? h.zoom.split(",").map(Number) : null;
    return show(h.run || doc.default, h.compare || null, zoom, scroll && !!h.run);
  }

  selRun.addEventListener("change", function () { show(selRun.value, state.compare, null, false).then(writeHash); });
  selCmp.addEventListener("change", function () { show(state.run, selCmp.value || null, null, false).then(writeHash); });
  document.getElementById("explorer-reset").addEventListener("click", function () {
    if (plots.length) { var t = plots[0].data[0]; plots[0].setScale("x", { min: t[0], max: t[t.length - 1] }); }
  });
  window.addEventListener("hashchange", function () { fromHash(true); });
  window.addEventListener("resize", function () { plots.forEach(function (p) { p.setSize({ width: width(), height: p.height }); }); });
  fromHash(true);
})();
