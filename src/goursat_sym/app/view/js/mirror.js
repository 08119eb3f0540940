/* goursat_sym interactive view: draw the page's figure, each mirrored trace completed by its image y -> -y.
 *
 * The page stores one half of a shell that its mirror image closes (goursat_sym.app.view.page): the
 * grid's vertices, colours and triangles and the fold lines, in the base traces and in every frame.
 * goursatView appends the image to the traces listed in fig.mirror, in the base figure and in every
 * frame, before Plotly.newPlot and Plotly.addFrames, so the first picture, the slider and the play
 * button all show the whole shell:
 *   mesh3d     x, z, intensity repeated, y -> [y, -y]; each triangle (i, j, k) gains
 *              (k + n, j + n, i + n), n the vertices of the half (a reflection flips orientation);
 *   scatter3d  the polyline, a gap (NaN) and its image.
 * goursat_sym.app.view.mirror is the same rule in Python (the figure a ShellView returns).
 */
var goursatView = (function () {
  "use strict";

  var TYPED = {
    i1: Int8Array, u1: Uint8Array, i2: Int16Array, u2: Uint16Array,
    i4: Int32Array, u4: Uint32Array, f4: Float32Array, f8: Float64Array
  };

  // A plotly typed-array spec {dtype, bdata} (base64, little-endian) as a typed array; others as they are.
  function decode(a) {
    if (a === null || typeof a !== "object" || typeof a.bdata !== "string") return a;
    var bin = atob(a.bdata), bytes = new Uint8Array(bin.length);
    for (var n = 0; n < bin.length; n++) bytes[n] = bin.charCodeAt(n);
    return new TYPED[a.dtype](bytes.buffer);
  }

  // a, then (gap: a NaN, then) sign * a, in an array of a's kind.
  function withImage(a, sign, gap) {
    var n = a.length, g = gap ? 1 : 0, out = new a.constructor(2 * n + g);
    for (var p = 0; p < n; p++) {
      out[p] = a[p];
      out[n + g + p] = sign * a[p];
    }
    if (gap) out[n] = NaN;
    return out;
  }

  function mirrorTrace(tr, type) {
    var gap = type === "scatter3d";
    if (!gap && type !== "mesh3d") throw new Error("goursatView: cannot mirror a " + type + " trace");
    ["x", "y", "z", "intensity"].forEach(function (key) { if (key in tr) tr[key] = decode(tr[key]); });
    if (!gap && "i" in tr) {
      var i = decode(tr.i), j = decode(tr.j), k = decode(tr.k), m = i.length, n = tr.x.length;
      var I = new Uint32Array(2 * m), J = new Uint32Array(2 * m), K = new Uint32Array(2 * m);
      for (var t = 0; t < m; t++) {
        I[t] = i[t]; J[t] = j[t]; K[t] = k[t];
        I[m + t] = k[t] + n; J[m + t] = j[t] + n; K[m + t] = i[t] + n;
      }
      tr.i = I; tr.j = J; tr.k = K;
    }
    ["x", "y", "z"].concat(gap ? [] : ["intensity"]).forEach(function (key) {
      if (key in tr) tr[key] = withImage(tr[key], key === "y" ? -1 : 1, gap);
    });
  }

  // fig: {data, layout, frames, config, mirror: [base trace indices]}; id: the div.  Returns newPlot's promise.
  return function goursatView(id, fig) {
    var types = {};
    (fig.mirror || []).forEach(function (t) {
      types[t] = fig.data[t].type;
      mirrorTrace(fig.data[t], types[t]);
    });
    (fig.frames || []).forEach(function (frame) {
      frame.data.forEach(function (tr, q) {
        var t = frame.traces[q];
        if (t in types) mirrorTrace(tr, types[t]);
      });
    });
    return Plotly.newPlot(id, fig.data, fig.layout, fig.config).then(function () {
      return Plotly.addFrames(id, fig.frames || []);
    });
  };
})();
