"""Forward sensitivities of the RK4 step and running costs carried as extra states (docs/tuning.md §1).

For a variant of :mod:`derivation.closed_loop`, the *augmented* state is the
closed-loop state x followed by the running costs c (``COST.names``), whose
rates are the integrands of the tuning objectives (:func:`cost_rates`):
c' = L(x, exo, p, hold, cp).  One classical RK4 step of the augmented state
uses the very stages of ``build_functions(...)["step"]`` (the x part is the same
expression graph), and the costs are integrated with the same weights, so the
cost of a run is the RK4 quadrature of its integrand along the computed
trajectory.

The functions of a variant (``auvsim_<variant>_<kind>``):

- ``sens_step(xa, Sa, exo0, exo_half, exo1, p, hold, Shold, h, dp, cp) -> (xa_next, Sa_next, aux)``:
  the augmented step and the directional derivative of the discrete step
  in ``directions`` directions at once (forward AD, ``ca.jtimes``):
  Sa_next = d xa_next/d(xa, hold, p) [Sa; Shold; dp].  Sa (len(xa) x directions)
  holds d xa / d theta and Shold d hold / d theta for the tuned parameters
  theta; dp (len(PARAM) x directions) is d p / d theta, so *which* parameters
  are tuned is a choice of seeds at run time, never a regeneration.
  ``aux`` is the plain step's auxiliary output (the loop's event checks).
- ``sens_control(x, Sx, exo, p, hold, Shold, dp) -> (y, Sy)``: the ``control``
  function at a sampling instant and its directional derivative, so that the
  zero-order hold carries the sensitivity of the held command.
- ``aug_step(xa, exo0, exo_half, exo1, p, hold, h, cp) -> (xa_next, aux)``: the
  augmented step alone (the forward pass of the adjoint).
- ``adj_step(xa, exo0, exo_half, exo1, p, hold, h, cp, lam) -> (lam_xa, lam_hold, lam_p)``:
  lam^T d xa_next / d(xa, hold, p), by CasADi's reverse AD (``ca.jtimes`` transposed):
  one backward step of the adjoint sweep, for every parameter at once.
- ``adj_control(x, exo, p, hold, mu) -> (y, lam_x, lam_hold, lam_p)``: the control
  and mu^T d y / d(x, hold, p), for the zero-order hold in the backward sweep.

Forward mode is generated from the one-direction ``sens_step`` and ``sens_control``, split by
:func:`derivation.tangent_c.split` (docs/tuning.md §9) into:

- ``sens_nominal(xa, exo0, exo_half, exo1, p, hold, h, cp) -> (xa_next, aux, partials)`` and
  ``control_nominal(x, exo, p, hold) -> (y, partials)`` (CasADi's C), the nominal outputs and
  the seed-free values the tangents read;
- ``sens_tangent`` and ``control_tangent`` (C of derivation/tangent_c.py): Sa_next and Sy for
  ``LANES`` directions per call, on vectors, from the partials and the seeds.

Columns of the seeds are directions; matrices are stored column-major
(CasADi's order): entry (i, j) at ``i + j * rows``.

The non-smooth operations (fmin/fmax of the limits, |.| of the damping and of
the costs, if_else of the hold flag) are differentiated as CasADi does: the
derivative of the branch that is active at the evaluation point.  The
derivative computed is therefore that of the discrete map the C loop computes,
wherever the active branches do not change under a small change of the
parameters (docs/tuning.md §2).
"""

from __future__ import annotations

import hashlib
import json

import casadi as ca

from . import c_source, layout, tangent_c
from .closed_loop import build_closed_loop, build_functions
from .controller import LawOptions

#: Directions per call of a tangent kernel (one vector of lanes); a group of directions takes
#: ceil(directions / LANES) calls per step after one nominal step, and groups can run on threads.
LANES = tangent_c.LANES

#: Variants with sensitivity kernels: the default scenario's law (remedy_bio), its linear twin
#: (the regulator comparison of docs/tuning.md §5), the faithful exact law (paper_exact), and every family
#: on the paper's vehicle and on the REMUS 100 with its fins (docs/baselines.md §7: every family tuned
#: with the same effort).
SENSITIVITY_VARIANTS = ("exact_bio", "remedy_bio", "remedy_linear", "los_pid", "ilos_pid", "alos_smc",
                        "remus100_fins_remedy_bio", "remus100_fins_los_pid", "remus100_fins_ilos_pid",
                        "remus100_fins_alos_smc", "remus100_fins_pvs_autopilots")

#: Kinds of the CasADi-generated sensitivity functions, in generation order (auvsim/tune/_sensitivity.c).
SENSITIVITY_KINDS = ("sens_nominal", "control_nominal", "aug_step", "adj_step", "adj_control")
#: Kinds of the tangent functions (derivation/tangent_c.py), in generation order.
TANGENT_KINDS = ("sens_tangent", "control_tangent")
#: Seed inputs and derivative outputs of the one-direction sens_step and sens_control.
_SPLITS = {"sens_step": ("sens_nominal", "sens_tangent", (1, 7, 9), (1,)),
           "sens_control": ("control_nominal", "control_tangent", (1, 5, 6), (1,))}

#: Running costs carried as extra states (their rates: :func:`cost_rates`).
COST = layout.VectorLayout.from_groups(
    ("tracking", ("cost_E2",)),             # E^2, m^2
    ("corner", ("cost_E_pow", "cost_E_exp")),  # E_s^P (p-norm), exp(beta (E_s - shift)) (log-sum-exp)
    ("inputs", ("cost_input_energy",)),    # sum_j (tau_j / tau_scale_j)^2 of the applied input
    ("beyond", ("cost_beyond",)),          # smooth count of the channels whose command exceeds its limit
    ("decoupling", ("cost_det_margin",)),  # (max(0, 1 - |det(I - G)| / det_margin))^2
)

#: Parameters of the cost integrands (not differentiated): the run-time settings of the objectives.
COST_PARAMS = layout.VectorLayout.from_groups(
    ("corner", ("p_norm", "lse_beta", "lse_shift")),
    ("inputs", ("tau_scale_u", "tau_scale_q", "tau_scale_r")),
    ("beyond", ("beyond_width",)),
    ("decoupling", ("det_margin",)),
)

#: Layouts written into generated/sensitivity_manifest.json.
LAYOUTS = {"cost": COST, "cost_params": COST_PARAMS}

#: E in the log-sum-exp integrand is sqrt(E^2 + E_SMOOTHING^2), m: |.| is not differentiable at E = 0,
#: where the shaped start (docs/default_scenario.md, D6) begins every run.
E_SMOOTHING = 1e-3
#: Input limits at or above this are "no limit" (inf) for the smooth time-beyond count.
_NO_LIMIT = 1e300


def _smooth_step(z):
    """0.5 (1 + tanh(z / 2)), the logistic function written so that its derivative stays finite for any z."""
    return 0.5 * (1 + ca.tanh(z / 2))


def cost_rates(cl, cp):
    """The integrands of the running costs at one state (:data:`COST` order).

    Parameters
    ----------
    cl : derivation.closed_loop.ClosedLoop
    cp : SX
        Cost parameters (:data:`COST_PARAMS`).

    Notes
    -----
    - E is the true position error |R^T (p - p_d)| (docs/law.md §1); in the corner integrands
      ``cost_E_pow`` = E_s^P and ``cost_E_exp`` it is E_s = sqrt(E^2 + E_SMOOTHING^2), which is
      smooth at E = 0 and differs from E by at most 1 mm.
    - ``cost_beyond`` replaces the indicator of |tau_cmd,j| > tau_max,j (the metric
      ``time_beyond_limit_s``, whose derivative is zero almost everywhere) by a logistic
      step of relative width ``beyond_width``; a channel without a limit counts 0.
    - ``cost_det_margin`` is zero while |det(I - G)| >= ``det_margin`` and grows
      quadratically below it (C1): a barrier that keeps the exact law's implicit
      solve away from its singularity (docs/law.md §5).
    """
    q = cl.quantities
    P = cp[COST_PARAMS.index("p_norm")]
    beta = cp[COST_PARAMS.index("lse_beta")]
    shift = cp[COST_PARAMS.index("lse_shift")]
    scale = cp[COST_PARAMS.slice("inputs")]
    width = cp[COST_PARAMS.index("beyond_width")]
    margin = cp[COST_PARAMS.index("det_margin")]
    E2 = q["e_x"] ** 2 + q["e_y"] ** 2 + q["e_z"] ** 2
    E2_smooth = E2 + E_SMOOTHING ** 2
    E = ca.sqrt(E2_smooth)
    tau, cmd, tau_max = q["tau_applied"], q["tau_cmd"], q["tau_max"]
    energy = sum((tau[j] / scale[j]) ** 2 for j in range(3))
    beyond = 0
    for j in range(3):
        limited = tau_max[j] < _NO_LIMIT
        safe_max = ca.if_else(limited, tau_max[j], 1.0)
        beyond += ca.if_else(limited, _smooth_step((ca.fabs(cmd[j]) - safe_max) / (width * safe_max)), 0.0)
    det = q["decoupling_det"]
    det_margin = ca.fmax(0, 1 - ca.fabs(det) / margin) ** 2
    rates = {"cost_E2": E2, "cost_E_pow": E2_smooth ** (P / 2), "cost_E_exp": ca.exp(beta * (E - shift)),
             "cost_input_energy": energy, "cost_beyond": beyond, "cost_det_margin": det_margin}
    return ca.vertcat(*(rates[n] for n in COST.names))


def build_sensitivity_functions(name, options, directions=1, cse=True):
    """The sensitivity functions of one variant (see the module docstring), and two in-process helpers.

    Returns
    -------
    dict
        ``sens_step``, ``sens_control`` (with ``directions`` directions; the forward kernels are
        split from the one-direction ones, :func:`forward_kernels`), ``aug_step``, ``adj_step``,
        ``adj_control`` (generated), and, for checks only:
        ``cost_step(xa, exo0, exo_half, exo1, p, hold, h, cp) -> xa_next`` (the
        augmented step without sensitivities, for CasADi's own AD of a chain of
        steps) and ``cost_rate(x, exo, p, hold, cp) -> c'``.
    """
    fs = build_functions(name, options, cse=cse)
    rhs, aux_of, control = fs["rhs"], fs["aux"], fs["control"]
    cl = build_closed_loop(options)
    cp = ca.SX.sym("cp", len(COST_PARAMS))
    vectors = cl.layouts  # the variant's family (layout.FAMILY_LAYOUTS)
    STATE, EXO, PARAM, HOLD = (vectors[k] for k in ("state", "exo", "param", "hold"))
    opts = {"cse": cse}
    prefix = f"{layout.PROJECT_PREFIX}_{name}"
    cost_rate = ca.Function(f"{prefix}_cost_rate", [cl.x, cl.exo, cl.p, cl.hold, cp],
                            [ca.densify(cost_rates(cl, cp))], ["x", "exo", "p", "hold", "cp"], ["c_dot"], opts)

    nx, nc = len(STATE), len(COST)
    xa = ca.SX.sym("xa", nx + nc)
    x0 = xa[:nx]
    e0, e1, e2 = (ca.SX.sym(n, len(EXO)) for n in ("exo0", "exo_half", "exo1"))
    p = ca.SX.sym("p", len(PARAM))
    hold = ca.SX.sym("hold", len(HOLD))
    h = ca.SX.sym("h")
    # the stages of derivation.closed_loop.build_functions' step, and the costs at the same stages
    k1 = rhs(x0, e0, p, hold)
    x2 = x0 + h / 2 * k1
    k2 = rhs(x2, e1, p, hold)
    x3 = x0 + h / 2 * k2
    k3 = rhs(x3, e1, p, hold)
    x4 = x0 + h * k3
    k4 = rhs(x4, e2, p, hold)
    x_next = x0 + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    l1, l2, l3, l4 = (cost_rate(s, e, p, hold, cp) for s, e in ((x0, e0), (x2, e1), (x3, e1), (x4, e2)))
    c_next = xa[nx:] + h / 6 * (l1 + 2 * l2 + 2 * l3 + l4)
    xa_next = ca.vertcat(x_next, c_next)
    aux = aux_of(x0, e0, p, hold)
    cost_step = ca.Function(f"{prefix}_cost_step", [xa, e0, e1, e2, p, hold, h, cp], [xa_next],
                            ["xa", "exo0", "exo_half", "exo1", "p", "hold", "h", "cp"], ["xa_next"], opts)

    Sa = ca.SX.sym("Sa", nx + nc, directions)
    Shold = ca.SX.sym("Shold", len(HOLD), directions)
    dp = ca.SX.sym("dp", len(PARAM), directions)
    Sa_next = ca.jtimes(xa_next, ca.vertcat(xa, hold, p), ca.vertcat(Sa, Shold, dp))
    sens_step = ca.Function(
        f"{prefix}_sens_step", [xa, Sa, e0, e1, e2, p, hold, Shold, h, dp, cp],
        [xa_next, ca.densify(Sa_next), ca.densify(aux)],
        ["xa", "Sa", "exo0", "exo_half", "exo1", "p", "hold", "Shold", "h", "dp", "cp"],
        ["xa_next", "Sa_next", "aux"], opts)

    x = ca.SX.sym("x", nx)
    Sx = ca.SX.sym("Sx", nx, directions)
    exo = ca.SX.sym("exo", len(EXO))
    y = control(x, exo, p, hold)
    Sy = ca.jtimes(y, ca.vertcat(x, hold, p), ca.vertcat(Sx, Shold, dp))
    sens_control = ca.Function(
        f"{prefix}_sens_control", [x, Sx, exo, p, hold, Shold, dp], [ca.densify(y), ca.densify(Sy)],
        ["x", "Sx", "exo", "p", "hold", "Shold", "dp"], ["y", "Sy"], opts)

    # reverse mode, for the adjoint sweep (docs/tuning.md §8): the augmented step alone, and the
    # transposed Jacobian of the step and of the control times a vector (CasADi's reverse AD)
    nxa, nhold = nx + nc, len(HOLD)
    aug_step = ca.Function(f"{prefix}_aug_step", [xa, e0, e1, e2, p, hold, h, cp], [xa_next, ca.densify(aux)],
                           ["xa", "exo0", "exo_half", "exo1", "p", "hold", "h", "cp"], ["xa_next", "aux"], opts)
    lam = ca.SX.sym("lam", nxa)
    adjoint = ca.densify(ca.jtimes(xa_next, ca.vertcat(xa, hold, p), lam, True))
    adj_step = ca.Function(
        f"{prefix}_adj_step", [xa, e0, e1, e2, p, hold, h, cp, lam],
        [adjoint[:nxa], adjoint[nxa:nxa + nhold], adjoint[nxa + nhold:]],
        ["xa", "exo0", "exo_half", "exo1", "p", "hold", "h", "cp", "lam"], ["lam_xa", "lam_hold", "lam_p"], opts)
    mu = ca.SX.sym("mu", y.numel())
    adjoint_y = ca.densify(ca.jtimes(y, ca.vertcat(x, hold, p), mu, True))
    adj_control = ca.Function(
        f"{prefix}_adj_control", [x, exo, p, hold, mu],
        [ca.densify(y), adjoint_y[:nx], adjoint_y[nx:nx + nhold], adjoint_y[nx + nhold:]],
        ["x", "exo", "p", "hold", "mu"], ["y", "lam_x", "lam_hold", "lam_p"], opts)
    return {"sens_step": sens_step, "sens_control": sens_control, "aug_step": aug_step, "adj_step": adj_step,
            "adj_control": adj_control, "cost_step": cost_step, "cost_rate": cost_rate}


def forward_kernels(name, fs):
    """The forward-mode kernels of variant ``name`` from its one-direction functions ``fs``
    (:func:`build_sensitivity_functions` with ``directions=1``): ``sens_nominal`` and
    ``control_nominal`` (CasADi functions) and ``sens_tangent`` and ``control_tangent``
    (:func:`derivation.tangent_c.split`'s C)."""
    prefix = f"{layout.PROJECT_PREFIX}_{name}"
    out = {}
    for source, (nominal, tangent, seeds, derivatives) in _SPLITS.items():
        if fs[source].size2_in(seeds[0]) != 1:
            raise ValueError(f"{source} must have one direction to be split")
        out[nominal], out[tangent] = tangent_c.split(fs[source], seeds, derivatives, f"{prefix}_{nominal}",
                                                     f"{prefix}_{tangent}")
    return out


def build_all(variants=SENSITIVITY_VARIANTS):
    """The sensitivity functions of every variant in ``variants`` (sorted by name, as generated),
    with their forward kernels (:func:`forward_kernels`)."""
    out = {}
    for name in sorted(variants):
        fs = build_sensitivity_functions(name, LawOptions(**layout.GENERATED_VARIANTS[name]))
        out[name] = {**fs, **forward_kernels(name, fs)}
    return out


# --- code generation (called by derivation.codegen.generate) -----------------------------------
#: Each variant's kernels go into a C file of their own, so that the build compiles them in parallel.
SOURCE_PREFIX = "auvsim_sensitivity"
REGISTRY_NAME = "auvsim_sensitivity_registry.h"
MANIFEST_NAME = "sensitivity_manifest.json"


def source_name(variant):
    """The generated C file (without suffix) of one variant's sensitivity kernels (CasADi's C)."""
    return f"{SOURCE_PREFIX}_{variant}"


def tangent_source_name(variant):
    """The generated C file (without suffix) of one variant's tangent kernels (derivation/tangent_c.py)."""
    return f"{SOURCE_PREFIX}_{variant}_tangent"


def _registry(functions):
    lines = [
        "/* Generated by derivation/sensitivity.py (through derivation/codegen.py): do not edit. */",
        "#ifndef AUVSIM_SENSITIVITY_REGISTRY_H",
        "#define AUVSIM_SENSITIVITY_REGISTRY_H",
        *(f'#include "{base(name)}.h"' for name in functions for base in (source_name, tangent_source_name)),
        f"#define AUVSIM_SENS_LANES {LANES}",
        f"#define AUVSIM_SENS_NCOST {len(COST)}",
        f"#define AUVSIM_SENS_NCOST_PARAMS {len(COST_PARAMS)}",
        "/* X-macro over the variants with sensitivity kernels, in manifest order. */",
        "#define AUVSIM_SENSITIVITY_VARIANTS(X) \\",
    ]
    lines += [f"    X({name}) \\" for name in functions]
    lines += ["", "#endif", ""]
    return "\n".join(lines)


def _manifest(functions, source_hashes):
    return {
        "generator": "derivation.sensitivity",
        "casadi_version": ca.__version__,
        "lanes": LANES,
        "layouts": {name: vector.as_manifest() for name, vector in LAYOUTS.items()},
        "variants": {
            name: {
                "source": f"{source_name(name)}.c",
                "source_sha256": source_hashes[name],
                "tangent_source": f"{tangent_source_name(name)}.c",
                "tangent_source_sha256": source_hashes[tangent_source_name(name)],
                "functions": {kind: c_source.describe(fs[kind]) for kind in SENSITIVITY_KINDS},
                "tangents": {kind: {key: fs[kind][key] for key in ("name", "seeds", "outputs", "partials",
                                                                   "operations")}
                             for kind in TANGENT_KINDS},
            }
            for name, fs in functions.items()
        },
    }


def generate_files():
    """The generated sensitivity files: name -> bytes (a C source and header per variant, the registry
    header and ``sensitivity_manifest.json``); deterministic."""
    functions = build_all()
    files, hashes = {}, {}
    for name, fs in functions.items():
        base = source_name(name)
        files[f"{base}.c"], files[f"{base}.h"] = c_source.generate(base, [fs[kind] for kind in SENSITIVITY_KINDS])
        hashes[name] = hashlib.sha256(files[f"{base}.c"]).hexdigest()
        base = tangent_source_name(name)
        source, header = tangent_c.c_source([fs[kind] for kind in TANGENT_KINDS], base)
        files[f"{base}.c"], files[f"{base}.h"] = source.encode(), header.encode()
        hashes[base] = hashlib.sha256(files[f"{base}.c"]).hexdigest()
    files[REGISTRY_NAME] = _registry(functions).encode()
    files[MANIFEST_NAME] = (json.dumps(_manifest(functions, hashes), indent=1, sort_keys=True) + "\n").encode()
    return files
