{#- The run page's script: the 3-D marker follows the time under the mouse in the time series, and the
    vertical axes of the time series fit the shown time range.  Uses plotly.js' documented events only. -#}
(function () {
  var ts = document.getElementById('timeseries'), p3 = document.getElementById('path3d');
  if (!ts || !p3 || !window.Plotly) { return; }
  var marker = p3.data.length - 1;
  function nearest(xs, t) {
    var lo = 0, hi = xs.length - 1;
    while (hi - lo > 1) { var mid = (lo + hi) >> 1; if (xs[mid] < t) { lo = mid; } else { hi = mid; } }
    return (Math.abs(xs[hi] - t) < Math.abs(xs[lo] - t)) ? hi : lo;
  }
  ts.on('plotly_hover', function (ev) {
    if (!ev.points.length) { return; }
    var path = p3._fullData[0], i = nearest(path.customdata, ev.points[0].x);
    Plotly.restyle(p3, {x: [[path.x[i]]], y: [[path.y[i]]], z: [[path.z[i]]]}, [marker]);
  });
  var busy = false;
  function fit(range) {
    var update = {}, axes = {};
    ts._fullData.forEach(function (tr) {
      var ax = tr.yaxis.replace('y', 'yaxis'), xs = tr.x, ys = tr.y, lo = Infinity, hi = -Infinity;
      for (var i = 0; i < xs.length; i++) {
        if (range && (xs[i] < range[0] || xs[i] > range[1])) { continue; }
        var v = ys[i]; if (isFinite(v)) { if (v < lo) { lo = v; } if (v > hi) { hi = v; } }
      }
      var a = axes[ax] || (axes[ax] = [Infinity, -Infinity]);
      a[0] = Math.min(a[0], lo); a[1] = Math.max(a[1], hi);
    });
    (ts.layout.shapes || []).forEach(function (s) {  // keep the input limits in view
      if (s.type === 'line' && s.y0 === s.y1 && s.yref && s.yref !== 'paper') {
        var a = axes[s.yref.replace('y', 'yaxis')]; if (a) { a[0] = Math.min(a[0], s.y0); a[1] = Math.max(a[1], s.y0); }
      }
    });
    Object.keys(axes).forEach(function (ax) {
      var a = axes[ax]; if (!isFinite(a[0]) || !isFinite(a[1])) { return; }
      var pad = 0.06 * ((a[1] - a[0]) || Math.abs(a[1]) || 1);
      update[ax + '.range'] = [a[0] - pad, a[1] + pad];
    });
    busy = true;
    Plotly.relayout(ts, update).then(function () { busy = false; }, function () { busy = false; });
  }
  ts.on('plotly_relayout', function (ev) {
    if (busy) { return; }
    var keys = Object.keys(ev), range = null, changed = false;
    keys.forEach(function (k) {
      if (/^xaxis\d*\.range\[0\]$/.test(k)) { range = [ev[k], ev[k.replace('[0]', '[1]')]]; changed = true; }
      else if (/^xaxis\d*\.range$/.test(k)) { range = ev[k]; changed = true; }
      else if (/^xaxis\d*\.autorange$/.test(k)) { changed = true; }
    });
    if (changed) { fit(range); }
  });
  fit(null);
})();
