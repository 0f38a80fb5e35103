"""Sensitivity kernels of every variant that has them, on both plants (docs/tuning.md §1, docs/baselines.md §7).

Each family's kernels are held against the plain compiled rollout (the same discrete map), central
finite differences of the objective, and the adjoint sweep; tests/test_sensitivity.py holds the
default law's in depth and every variant's tangent kernels against CasADi at random points.
"""

import math

import numpy as np
import pytest
from sensitivity_scenarios import SENSITIVITY_SCENARIOS, sensitivity_scenario

import auvsim
from auvsim.tune import objectives, sensitivity

OBJECTIVE = objectives.parse("tracking=1,input_energy=0.2,beyond_limits=0.1")

#: Three gains each variant reads (the REMUS's families: the same as on the paper's vehicle).
_PARAMS = {"paper": ("k1", "k4", "A_u"), "los_pid": ("los_delta_h", "pid_kp_psi", "speed_k"),
           "ilos_pid": ("ilos_kappa_h", "pid_kd_psi", "los_delta_v"),
           "alos_smc": ("alos_gamma_h", "smc_lambda_psi", "ref_omega_psi"),
           "pvs_autopilots": ("pvs_kp_z", "pvs_lambda", "pvs_ref_omega")}
#: Seconds of each run: the exact law meets its decoupling singularity within 2 s (docs/law.md §5).
_T_FINAL = {"exact_bio": 1.5}
#: Relative step of the central differences: 1e-4, where smaller steps drown in the rounding of the
#: objective; 1e-6 where the objective curves within 1e-4 (near the exact law's singularity; the paper's law
#: on the REMUS, whose fins saturate), the differences converging to the gradient as the step shrinks.
_FD_STEP = {"exact_bio": 1e-6, "remus100_fins_remedy_bio": 1e-6}


def _case(variant):
    sc = sensitivity_scenario(variant, _T_FINAL.get(variant, 30.0))
    if sc.controller.family == "paper":  # without the projection of the estimates (D5), whose switch makes
        sc = sc.updated({"controller": {"estimate_bounds": [math.inf] * 3}})  # the step discontinuous (docs/tuning.md §2)
    params = ("k1", "k3", "k5") if variant == "remedy_linear" else _PARAMS[sc.controller.family]
    return sc, params


def test_every_variant_with_kernels_has_a_scenario():
    assert set(SENSITIVITY_SCENARIOS) == set(sensitivity.variant_names())
    plants = {sensitivity_scenario(v).plant.model for v in sensitivity.variant_names()}
    assert plants == {"paper", "remus100"}


@pytest.mark.parametrize("variant", sensitivity.variant_names())
def test_family_gradient_against_the_rollout_differences_and_the_adjoint(variant):
    sc, params = _case(variant)
    vectors = sc.layouts
    p0 = sc.param_vector()
    theta = np.array([p0[vectors.param.index(n)] for n in params])

    def at(values, **kw):
        p = sensitivity.apply_parameters(p0, params, values, vectors.param)
        return objectives.value_and_gradient(OBJECTIVE, sc, params, p=p, **kw)

    value = at(theta)
    ds = auvsim.simulate(sc, record_every=10**6)
    assert value.result.steps_done == ds.attrs["steps_done"] and (value.result.event or "") == ds.attrs["event"]
    # the nominal run is the plain rollout's discrete map, bit for bit
    np.testing.assert_array_equal(value.result.x_final, [float(ds[n].values[-1]) for n in vectors.state.names])
    assert np.all(np.isfinite(value.gradient)) and np.any(value.gradient != 0)

    fd = np.empty(len(params))
    for i in range(len(params)):
        eps = _FD_STEP.get(variant, 1e-4) * abs(theta[i])
        up, down = theta.copy(), theta.copy()
        up[i] += eps
        down[i] -= eps
        fd[i] = (at(up).value - at(down).value) / (2 * eps)
    scale = np.abs(theta) * np.maximum(np.abs(value.gradient), 1e-2 * np.max(np.abs(value.gradient)))
    error = np.abs(fd - value.gradient) * np.abs(theta)
    assert np.all(error <= 2e-5 * scale), (variant, fd, value.gradient)

    adjoint = at(theta, mode="adjoint")
    assert adjoint.value == value.value
    g = value.gradient
    assert np.all(np.abs(adjoint.gradient - g) <= 1e-9 * np.maximum(np.abs(g), 1e-6 * np.max(np.abs(g))))


def test_a_remus_gain_is_found_in_the_remus_layout():
    """The parameter helpers take the family's layout: the REMUS's vector is longer than the paper's, and a
    gain sits at another index in it."""
    sc = sensitivity_scenario("remus100_fins_los_pid")
    paper = auvsim.manifest.PARAM
    assert len(sc.layouts.param) != len(paper)
    assert sc.layouts.param.index("pid_kp_psi") != paper.index("pid_kp_psi")
    seeds = sensitivity.seed_matrix(("pid_kp_psi", "B_u"), sc.layouts.param)
    assert seeds.shape == (2, len(sc.layouts.param))
    assert seeds[0, sc.layouts.param.index("pid_kp_psi")] == 1 and seeds[0].sum() == 1
    assert seeds[1, sc.layouts.param.index("B_u")] == seeds[1, sc.layouts.param.index("D_u")] == 1
    p = sensitivity.apply_parameters(sc.param_vector(), ("pid_kp_psi",), (7.5,), sc.layouts.param)
    assert p[sc.layouts.param.index("pid_kp_psi")] == 7.5


def test_one_tuning_iteration_on_the_remus():
    """``auvsim tune``'s optimiser on a REMUS scenario: the start is the scenario's own values (read in its
    layout), the tuned scenario holds the tuned values where the REMUS's runs read them."""
    from auvsim.tune import optimize  # noqa: PLC0415

    sc = sensitivity_scenario("remus100_fins_los_pid", 30.0)
    names = ("pid_kp_psi", "los_delta_h")
    result = optimize.tune(sc, names, objectives.parse("tracking"), maxiter=1, threads=1)
    np.testing.assert_array_equal(result.theta0, [sc.controller.pid_heading[0], sc.controller.lookahead[0]])
    assert result.best.value <= result.start.value and np.any(result.theta != result.theta0)
    tuned = sc.updated(optimize.scenario_changes(names, result.theta, sc))
    p = tuned.param_vector()
    np.testing.assert_array_equal([p[tuned.layouts.param.index(n)] for n in names], result.theta)


@pytest.mark.parametrize("variant, name, message", [
    ("remus100_fins_pvs_autopilots", "model_m66", r"model_m66 is not used by the 'pvs_autopilots' family"),
    ("remus100_fins_los_pid", "k4", r"k4 is not used by the 'los_pid' family"),
    ("remus100_fins_los_pid", "n_max", r"'n_max' is not a tunable parameter"),
])
def test_the_remus_tuning_refuses_what_it_cannot_tune(variant, name, message):
    """A parameter the variant's loop does not read (the manifest's ``params_read``) has a zero gradient; a
    parameter of the plant is not the controller's to tune."""
    from auvsim.exceptions import ArgumentError  # noqa: PLC0415
    from auvsim.tune import optimize  # noqa: PLC0415

    with pytest.raises(ArgumentError, match=message):
        optimize.tune(sensitivity_scenario(variant, 30.0), (name,), objectives.parse("tracking"), maxiter=1)


def test_params_read_is_what_the_loop_depends_on():
    """The manifest's ``params_read`` (derivation/codegen.py) against the CasADi closed loop, on both plants."""
    import casadi as ca  # noqa: PLC0415

    from derivation import closed_loop, layout  # noqa: PLC0415
    from derivation.controller import LawOptions  # noqa: PLC0415

    for variant, reads, skips in (("remedy_bio", "k4", "los_delta_h"), ("los_pid", "los_delta_h", "k4"),
                                  ("remus100_fins_pvs_autopilots", "pvs_lambda", "model_m66")):
        cl = closed_loop.build_closed_loop(LawOptions(**layout.GENERATED_VARIANTS[variant]))
        names = cl.layouts["param"].names
        read = {n for i, n in enumerate(names) if ca.depends_on(cl.x_dot, cl.p[i])}
        assert set(auvsim.manifest.params_read(variant)) == read, variant  # the control reads nothing else
        assert reads in read and skips not in read
