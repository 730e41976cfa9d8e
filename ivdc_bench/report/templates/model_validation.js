/* The model-validation section's figures (ivdc_bench.report.model_validation_section): every measured
   run of a manoeuvre on its corridor, one row of charts a run, one chart a variable, drawn with the
   report's inlined uPlot. The corridor is shaded, the model's curve dashed, the measured curve black
   and red where it leaves the corridor. Each figure .mv-view[data-runs][data-variables] carries
   data-state (drawn, error, unsupported) and data-outside (per run, the variables with a sample
   outside, as drawn) for a reader's scripts and the browser test. */
(function () {
  "use strict";
  var dataEl = document.getElementById("model-validation-data");
  if (!dataEl) return;
  var views = Array.prototype.slice.call(document.querySelectorAll(".mv-view"));
  if (typeof uPlot === "undefined") {
    views.forEach(function (el) { el.setAttribute("data-state", "unsupported"); });
    return;
  }
  var data = JSON.parse(dataEl.textContent);
  var C = { band: "rgba(31, 119, 180, 0.16)", edge: "rgba(31, 119, 180, 0.55)", model: "#1f77b4",
            measured: "#222222", out: "#d62728" };

  function decode(p) {
    var lo = p[0], step = p[1];
    return p[2].map(function (c) { return c < 0 ? null : lo + step * c; });
  }

  function outsideOf(m, lo, hi) {
    var n = 0;
    var out = m.map(function (v, i) {
      var bad = v !== null && lo[i] !== null && hi[i] !== null && (v < lo[i] || v > hi[i]);
      if (bad) n++;
      return bad ? v : null;
    });
    return { values: out, n: n };
  }

  function chartWidth(box, columns) {
    var w = box.clientWidth || 960;
    return Math.max(260, Math.floor(w / columns) - 14);
  }

  function drawView(el) {
    var vars = JSON.parse(el.getAttribute("data-variables"));
    var ids = (el.getAttribute("data-runs") || "").split(",").filter(function (k) { return data[k]; });
    var box = el.querySelector(".mv-charts");
    var xLabel = el.getAttribute("data-x-label");
    var drawnOutside = {};
    if (!ids.length) { el.setAttribute("data-state", "error"); return; }
    ids.forEach(function (id) {
      var rec = data[id];
      var keys = Object.keys(rec.vars);
      var row = document.createElement("div");
      row.className = "mv-row";
      var h = document.createElement("h4");
      h.textContent = rec.title;
      h.className = rec.inside ? "mv-inside" : "mv-outside";
      row.appendChild(h);
      box.appendChild(row);
      drawnOutside[id] = [];
      keys.forEach(function (key) {
        var p = rec.vars[key], meta = vars[key] || { what: key, unit: "" };
        var m = decode(p.measured), y = decode(p.model), lo = decode(p.low), hi = decode(p.high);
        var out = outsideOf(m, lo, hi);
        if (out.n) drawnOutside[id].push(key);
        var cell = document.createElement("div");
        cell.className = "mv-cell";
        row.appendChild(cell);
        var opts = {
          width: chartWidth(box, Math.min(keys.length, 3)), height: 180,
          title: meta.what + " [" + meta.unit + "]",
          scales: { x: { time: false } },
          series: [
            { label: xLabel },
            { label: "corridor low", stroke: C.edge, width: 1, points: { show: false } },
            { label: "corridor high", stroke: C.edge, width: 1, points: { show: false } },
            { label: "model", stroke: C.model, width: 1.3, dash: [6, 4], points: { show: false } },
            { label: "measured", stroke: C.measured, width: 1.4, points: { show: false } },
            { label: "outside", stroke: C.out, width: 2.5, points: { show: true, size: 4, fill: C.out } }
          ],
          bands: [{ series: [2, 1], fill: C.band }],
          axes: [{ label: xLabel }, { size: 55 }],
          legend: { show: false },
          cursor: { drag: { x: true, y: false } }
        };
        new uPlot(opts, [rec.x, lo, hi, y, m, out.values], cell);
      });
    });
    el.setAttribute("data-outside", JSON.stringify(drawnOutside));
    el.setAttribute("data-state", "drawn");
    var status = el.querySelector(".mv-status");
    if (status) status.textContent = "";
  }

  views.forEach(function (el) {
    try { drawView(el); } catch (e) {
      el.setAttribute("data-state", "error");
      var s = el.querySelector(".mv-status");
      if (s) s.textContent = "cannot draw the figure: " + e;
    }
  });
})();
