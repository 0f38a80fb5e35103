"""The scenario's reference as C: ``<prefix>_reference_jet(r, t, jet)`` gives the jet of
:mod:`auvsim.signals.references` at any time, bit for bit (``auvsim export --reference``; docs/export.md §2).

The C mirrors each built-in type's NumPy code operation by operation: the helix, waypoints (the polyline and
its rounded pieces), the sequence of pieces with blended switches (section5), and the shaped start. The
geometry that the Python reference computes once when it is built (the pieces of a rounded polyline, their
start times) is exported as the tables it computed, so that the C evaluates the same numbers; an expression
reference (``type = "expression"``, the user's formula) has no generator and is refused.

Powers are the C library's ``pow``, as the Python computes them (``w**2`` of a Python float, ``libm.power``):
GCC would turn ``pow(x, 2.0)`` into ``x * x``, which may round otherwise, so the exponent passes through a
volatile.  Every number of the reference is a field of ``<prefix>_reference``, its default from the scenario.
"""

from __future__ import annotations

import numpy as np

from derivation import c_source

from ..signals import references as refs
from .errors import ExportError

#: jet index of derivative level k (0..3) of axis a (0, 1, 2 for x, y, z): COLUMN[k][a]
COLUMN = refs.COLUMN


class _Writer:
    """Collects the struct's fields (with their defaults) and the node functions of one reference tree."""

    def __init__(self, p):
        self.p = p
        self.fields, self.defaults, self.functions = [], [], []
        self.counts = {}

    def name(self, kind):
        k = self.counts.get(kind, 0)
        self.counts[kind] = k + 1
        return f"{kind}{k}"

    def field(self, node, key, value, unit, doc, ctype="double"):
        """Add field ``node_key`` with the default ``value`` (a number or an array); return its C name."""
        value = np.asarray(value, dtype=float if ctype == "double" else int)
        dims = "".join(f"[{n}]" for n in value.shape)
        self.fields.append(f"    {ctype} {node}_{key}{dims}; /* [{unit}] {doc} */")
        literal = (c_source.c_literal if ctype == "double" else lambda v: str(int(v)))
        self.defaults.append(f"    /* {node}_{key} */ {_initializer(value, literal)},")
        return f"r->{node}_{key}"

    def node(self, ref):
        """Write the function of ``ref`` (recursively its parts); return its name."""
        for kind, writer in ((refs.ShapedStart, self._shaped), (refs.Sequence, self._sequence),
                             (refs.Helix, self._helix), (refs.Waypoints, self._waypoints)):
            if isinstance(ref, kind):
                return writer(ref)
        raise ExportError(f"--reference: an {type(ref).__name__.lower()} reference has no C generator (the helix, waypoints "
                          "and section5 references, with or without the shaped start, have one); give the "
                          "controller its jet")

    def _function(self, node, body):
        name = f"{self.p}_reference_{node}"
        self.functions.append(f"static void {name}(const {self.p}_reference *r, double t, double *jet) {{\n"
                              + body + "}\n")
        return name

    def _helix(self, ref):
        n = self.name("helix")
        center = self.field(n, "center", ref.center, "m", "centre (x, y)")
        R = self.field(n, "radius", ref.radius, "m", "radius")
        w = self.field(n, "omega", ref.omega, "rad/s", "angular rate")
        climb = self.field(n, "climb", ref.climb, "m/s", "dive rate (z down)")
        z0 = self.field(n, "z0", ref.z0, "m", "depth at t = 0")
        phase = self.field(n, "phase", ref.phase, "rad", "phase at t = 0")
        (x0, y0, z0_), (x1, y1, z1), (x2, y2, _), (x3, y3, _) = COLUMN
        body = (f"    const double R = {R}, w = {w};\n"
                f"    const double a = w * t + {phase};\n"
                "    const double s = sin(a), c = cos(a);\n"
                "    zero(jet);\n"
                f"    jet[{x0}] = {center}[0] + R * s;\n    jet[{y0}] = {center}[1] + R * c;\n"
                f"    jet[{z0_}] = {z0} + {climb} * t;\n"
                f"    jet[{x1}] = R * w * c;\n    jet[{y1}] = -R * w * s;\n    jet[{z1}] = {climb};\n"
                f"    jet[{x2}] = -R * library_pow(w, 2.0) * s;\n    jet[{y2}] = -R * library_pow(w, 2.0) * c;\n"
                f"    jet[{x3}] = -R * library_pow(w, 3.0) * c;\n    jet[{y3}] = R * library_pow(w, 3.0) * s;\n")
        return self._function(n, body)

    def _waypoints(self, ref):
        n = self.name("waypoints")
        speed = self.field(n, "speed", ref.speed, "m/s", "speed along the path")
        if ref.corner_radius == 0:
            pts = self.field(n, "points", ref._pts, "m", "the points")
            times = self.field(n, "times", ref._times, "s", "the times the points are reached")
            dirs = self.field(n, "directions", ref._dirs, "1", "unit vector of each segment")
            nseg = len(ref._dirs)
            body = (f"    int seg = 0, i;\n    zero(jet);\n"
                    f"    for (i = 1; i < {nseg}; i++) if (t >= {times}[i]) seg = i;\n"
                    "    for (i = 0; i < 3; i++) {\n"
                    f"        const double vel = {speed} * {dirs}[seg][i];\n"
                    f"        jet[{COLUMN[0][0]} + i] = {pts}[seg][i] + vel * (t - {times}[seg]);\n"
                    f"        jet[{COLUMN[1][0]} + i] = vel;\n    }}\n")
            return self._function(n, body)
        pieces = ref._pieces
        R = self.field(n, "corner_radius", ref.corner_radius, "m", "radius of the rounded corners")
        starts = self.field(n, "starts", ref._starts, "s", "start time of each piece")
        kinds = self.field(n, "arc", [int(piece[0] == "arc") for piece in pieces], "1",
                           "1 where the piece is an arc, 0 where a line", ctype="int")
        origin = self.field(n, "origin", [piece[1] for piece in pieces], "m", "a line's start, an arc's centre")
        a = self.field(n, "a", [piece[2] for piece in pieces], "1",
                       "a line's direction, an arc's unit vector from its centre to its start")
        b = self.field(n, "b", [np.zeros(3) if piece[3] is None else piece[3] for piece in pieces], "1",
                       "an arc's unit tangent at its start (0 on a line)")
        body = (f"    int k = 0, i;\n    const double v = {speed};\n    double tau;\n    zero(jet);\n"
                f"    for (i = 1; i < {len(pieces)}; i++) if (t >= {starts}[i]) k = i;\n"
                f"    tau = t - {starts}[k];\n"
                f"    if (!{kinds}[k]) {{\n        for (i = 0; i < 3; i++) {{\n"
                f"            jet[{COLUMN[0][0]} + i] = {origin}[k][i] + v * tau * {a}[k][i];\n"
                f"            jet[{COLUMN[1][0]} + i] = v * {a}[k][i];\n        }}\n    }} else {{\n"
                f"        const double R = {R}, w = v / R, c = cos(w * tau), s = sin(w * tau);\n"
                "        for (i = 0; i < 3; i++) {\n"
                f"            jet[{COLUMN[0][0]} + i] = {origin}[k][i] + R * (c * {a}[k][i] + s * {b}[k][i]);\n"
                f"            jet[{COLUMN[1][0]} + i] = v * (-s * {a}[k][i] + c * {b}[k][i]);\n"
                f"            jet[{COLUMN[2][0]} + i] = -v * w * (c * {a}[k][i] + s * {b}[k][i]);\n"
                f"            jet[{COLUMN[3][0]} + i] = -v * w * w * (-s * {a}[k][i] + c * {b}[k][i]);\n"
                "        }\n    }\n")
        return self._function(n, body)

    def _sequence(self, ref):
        n = self.name("sequence")
        parts = [self.node(piece) for piece in ref.pieces]
        count = len(parts)
        starts = self.field(n, "starts", ref.starts, "s", "start time of each piece (the first from -infinity)")
        blends = self.field(n, "blends", list(ref.blends) + [0.0] * (count - 1 - len(ref.blends)) or [0.0], "s",
                            "duration of the blend centred on each switch (0: a step)")
        cases = "".join(f"    case {i}: {part}(r, t, jet); break;\n" for i, part in enumerate(parts))
        befores = "".join(f"        case {i}: {parts[i - 1]}(r, t, a); {part}(r, t, b); break;\n"
                          for i, part in enumerate(parts) if i > 0)
        body = (f"    int k = 0, i;\n    double a[{refs.JET_SIZE}] = {{0}}, b[{refs.JET_SIZE}] = {{0}};\n"
                f"    for (i = 1; i < {count}; i++) if (t >= {starts}[i]) k = i;\n"
                f"    switch (k) {{\n{cases}    default: break;\n    }}\n"
                f"    for (i = 1; i < {count}; i++) {{\n"
                f"        const double T = {blends}[i - 1];\n"
                f"        if (!(T > 0 && fabs(t - {starts}[i]) < T / 2)) continue;\n"
                f"        switch (i) {{\n{befores}        default: break;\n        }}\n"
                f"        blend(a, b, (t - {starts}[i] + T / 2) / T, T, jet);\n    }}\n")
        return self._function(n, body)

    def _shaped(self, ref):
        n = self.name("shaped")
        base = self.node(ref.base)
        start = self.field(n, "start", ref.start, "m", "the vehicle's initial position, where the reference starts")
        T = self.field(n, "duration", ref.duration, "s", "the blend's duration")
        t0 = self.field(n, "t0", ref.t0, "s", "the blend's start")
        offset = self.field(n, "offset", ref.blend_offset(), "m",
                            "start - the base reference at t0 (set by init and update from the fields above)")
        body = (f"    const double T = {T};\n    double g[4], weight[4];\n    int k, i;\n"
                f"    {base}(r, t, jet);\n"
                f"    if (!(t - {t0} < T)) return;\n"
                f"    smooth_step(clip01((t - {t0}) / T), T, g);\n"
                "    weight[0] = 1 - g[0];\n    weight[1] = -g[1];\n    weight[2] = -g[2];\n    weight[3] = -g[3];\n"
                "    for (k = 0; k < 4; k++)\n"
                f"        for (i = 0; i < 3; i++) jet[3 * k + i] += weight[k] * {offset}[i];\n")
        self.updates.append(f"    {base}(r, {t0}, jet);\n"
                            f"    for (i = 0; i < 3; i++) r->{n}_offset[i] = {start}[i] - jet[{COLUMN[0][0]} + i];\n")
        return self._function(n, body)


def _initializer(value, literal):
    if value.ndim == 0:
        return literal(value)
    return "{" + ", ".join(_initializer(v, literal) for v in value) + "}"


#: The helpers of the node functions (name -> (C, the helpers it calls)), written where a node uses them.
_HELPERS = {
    "zero": ("""\
static void zero(double *jet) {
    int i;
    for (i = 0; i < JET_SIZE; i++) jet[i] = 0.0;
}
""", ()),
    "library_pow": ("""\
/* The C library's pow: a volatile exponent keeps GCC from turning pow(x, 2.0) into x * x */
static double library_pow(double x, double k) {
    volatile double exponent = k;
    return pow(x, exponent);
}
""", ()),
    "clip01": ("""\
/* np.clip(x, 0, 1) */
static double clip01(double x) {
    return x < 0.0 ? 0.0 : (x > 1.0 ? 1.0 : x);
}
""", ()),
    "smooth_step": ("""\
/* g(x) = 35 x^4 - 84 x^5 + 70 x^6 - 20 x^7 and its first three time derivatives (x = (t - t0) / T) */
static void smooth_step(double x, double T, double g[4]) {
    const double p3 = library_pow(x, 3.0), p4 = library_pow(x, 4.0), p5 = library_pow(x, 5.0);
    const double p6 = library_pow(x, 6.0), p7 = library_pow(x, 7.0);
    g[0] = 35.0 * p4 - 84.0 * p5 + 70.0 * p6 - 20.0 * p7;
    g[1] = (140.0 * p3 - 420.0 * p4 + 420.0 * p5 - 140.0 * p6) / T;
    g[2] = (420.0 * (x * x) - 1680.0 * p3 + 2100.0 * p4 - 840.0 * p5) / library_pow(T, 2.0);
    g[3] = (840.0 * x - 5040.0 * (x * x) + 8400.0 * p3 - 4200.0 * p4) / library_pow(T, 3.0);
}
""", ("library_pow",)),
    "blend": ("""\
/* The jet of a + g (b - a) over a switch's window, by Leibniz's rule (x: the window's fraction) */
static void blend(const double *a, const double *b, double x, double T, double *jet) {
    static const double binomial[4][4] = {{1, 0, 0, 0}, {1, 1, 0, 0}, {1, 2, 1, 0}, {1, 3, 3, 1}};
    double g[4];
    int k, j, i;
    smooth_step(x, T, g);
    for (i = 0; i < JET_SIZE; i++) jet[i] = a[i];
    for (k = 0; k < 4; k++)
        for (j = 0; j <= k; j++)
            for (i = 0; i < 3; i++)
                jet[3 * k + i] += binomial[k][j] * g[j] * (b[3 * (k - j) + i] - a[3 * (k - j) + i]);
}
""", ("smooth_step",)),
}
#: The helpers each kind of node calls.
_NEEDS = {"helix": ("zero", "library_pow"), "waypoints": ("zero",), "sequence": ("blend",),
          "shaped": ("smooth_step", "clip01")}


def _helpers(kinds):
    """The helpers the nodes of ``kinds`` call, in the order of ``_HELPERS`` (each after those it calls)."""
    wanted, todo = set(), [h for kind in kinds for h in _NEEDS[kind]]
    while todo:
        name = todo.pop()
        if name not in wanted:
            wanted.add(name)
            todo.extend(_HELPERS[name][1])
    return "\n".join(code for name, (code, _) in _HELPERS.items() if name in wanted)


def sources(trajectory, info):
    """``{relative path: bytes}`` of the reference generator of ``trajectory`` (the scenario's
    :class:`~auvsim.signals.references.Reference`); raises :class:`ExportError` for a type without one."""
    if [COLUMN[k][a] for k in range(4) for a in range(3)] != list(range(refs.JET_SIZE)):
        raise ExportError("the jet layout is not (x, y, z) by derivative level: the reference generator assumes it")
    p, P = info["prefix"], info["prefix"].upper()
    w = _Writer(p)
    w.updates = []
    top = w.node(trajectory)
    header = f"""\
/* The reference of scenario '{info['scenario']}' as C, written by auvsim {info['auvsim_version']}
 * (`auvsim export --reference`; docs/export.md): {P}_reference_jet gives the jet that auvsim's simulation
 * computes at time t, bit for bit, built with the Makefile's STRICT flags. No allocation, no globals. */
#ifndef {P}_REFERENCE_H
#define {P}_REFERENCE_H

#define {P}_REFERENCE_NJET {refs.JET_SIZE}  /* x_d, y_d, z_d, then their first, second and third derivatives */

typedef struct {{
{chr(10).join(w.fields)}
}} {p}_reference;

/* The scenario's reference: every field its default, then {p}_reference_update. */
void {p}_reference_init({p}_reference *r);
/* Recompute the derived fields (a shaped start's offset) after a change of the others. */
void {p}_reference_update({p}_reference *r);
/* The jet at time t [s]: positions [m] (NED), velocities [m/s], accelerations [m/s^2], jerks [m/s^3]. */
void {p}_reference_jet(const {p}_reference *r, double t, double jet[{P}_REFERENCE_NJET]);

#endif
"""
    update = "".join(w.updates) or "    (void)r;\n"
    source = f"""\
/* Written by auvsim {info['auvsim_version']} from scenario '{info['scenario']}' (auvsim/export/reference.py). */
#include <math.h>
#include "{p}_reference.h"

#define JET_SIZE {P}_REFERENCE_NJET

{_helpers(w.counts)}
{chr(10).join(w.functions)}
static const {p}_reference DEFAULTS = {{
{chr(10).join(w.defaults)}
}};

void {p}_reference_update({p}_reference *r) {{
{"    double jet[JET_SIZE];" + chr(10) + "    int i;" + chr(10) if w.updates else ""}{update}}}

void {p}_reference_init({p}_reference *r) {{
    *r = DEFAULTS;
    {p}_reference_update(r);
}}

void {p}_reference_jet(const {p}_reference *r, double t, double jet[{P}_REFERENCE_NJET]) {{
    {top}(r, t, jet);
}}
"""
    return {f"include/{p}_reference.h": header.encode(), f"src/{p}_reference.c": source.encode()}
