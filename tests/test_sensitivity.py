"""Forward sensitivities of whole runs (derivation/sensitivity.py, auvsim/tune/_sensitivity.c, auvsim.tune.sensitivity).

Held against: the plain compiled rollout (the nominal trajectory), central finite differences of
the same objective at several parameter points, CasADi's own AD of the same chain of steps
evaluated in-process, and the in-process evaluation of the same kernels (hold and events).
"""

import hashlib
import json
from pathlib import Path

import casadi as ca
import numpy as np
import pytest
from sensitivity_scenarios import sensitivity_scenario

import auvsim
from auvsim import manifest
from auvsim.exceptions import ArgumentError
from auvsim.tune import objectives, sensitivity

PARAMS = ("k1", "k2", "k3", "k4", "k5", "c_u", "A_u", "B_q", "filter_omega", "virtual_velocity_max")
OBJECTIVE = objectives.parse("tracking=1,corner_pnorm=1,corner_lse=0.5,input_energy=0.2,beyond_limits=0.1")


@pytest.fixture(scope="module")
def short(short_corners):
    return short_corners


def _at(sc, names, values):
    return sensitivity.apply_parameters(sc.param_vector(), names, values)


def _objective(sc, p):
    return objectives.value_and_gradient(OBJECTIVE, sc, PARAMS, p=p)


def test_nominal_run_is_the_plain_rollout(short):
    value = objectives.value_and_gradient(OBJECTIVE, short, PARAMS)
    ds = auvsim.simulate(short, record_every=10**6)
    x_plain = np.array([float(ds[n].values[-1]) for n in manifest.STATE_NAMES])
    assert value.completed and value.result.steps_done == 4000
    np.testing.assert_array_equal(value.result.x_final, x_plain)  # the same discrete map, bit for bit


def test_exact_law_ends_at_the_same_event(paper_exact):
    sc = paper_exact.updated({"integrator": {"t_final": 2.0}})
    result = sensitivity.run(sc, ("k1", "k2"), objectives.cost_parameters(objectives.parse("det_margin"), sc))
    ds = auvsim.simulate(sc, record_every=1)
    assert result.event == ds.attrs["event"] == "decoupling_singularity"
    assert result.steps_done == ds.attrs["steps_done"]
    np.testing.assert_array_equal(result.x_final, [float(ds[n].values[-1]) for n in manifest.STATE_NAMES])


@pytest.mark.parametrize("point", [0, 1, 2])
def test_gradient_against_central_differences(short, point):
    rng = np.random.default_rng(np.random.SeedSequence(1300 + point))
    base = np.array([short.param_vector()[manifest.PARAM.index(n)] for n in PARAMS])
    theta = base * (1 if point == 0 else rng.uniform(0.8, 1.25, size=base.size))
    value = _objective(short, _at(short, PARAMS, theta))
    assert value.completed
    fd = np.empty(len(PARAMS))
    for i in range(len(PARAMS)):
        eps = 1e-5 * abs(theta[i])
        up, down = theta.copy(), theta.copy()
        up[i] += eps
        down[i] -= eps
        fd[i] = (_objective(short, _at(short, PARAMS, up)).value
                 - _objective(short, _at(short, PARAMS, down)).value) / (2 * eps)
    scale = np.abs(value.gradient) * np.abs(theta)  # sensitivities to relative changes
    error = np.abs(fd - value.gradient) * np.abs(theta)
    # 1e-5 relative to each sensitivity, or to 1 % of the largest for the ones near zero (FD noise)
    assert np.all(error <= 1e-5 * np.maximum(scale, 1e-2 * np.max(scale))), (fd, value.gradient)


def _casadi_chain_gradient(sc, names, cp, n_steps):
    """d(costs after n_steps)/d(theta) by CasADi's own reverse AD of the chain of augmented steps."""
    fs = sensitivity.casadi_functions(sc.variant)
    step = fs["cost_step"]
    theta = ca.MX.sym("theta", len(names))
    p0 = sc.param_vector()
    theta0 = np.array([p0[manifest.PARAM.index(n)] for n in names])
    p = ca.DM(p0) + ca.mtimes(ca.DM(sensitivity.seed_matrix(names).T), theta - theta0)  # p(theta0) = p0
    h = sc.integrator.h
    rows = auvsim.core.exogenous.ExoRows(sc, n_steps).rows(0, n_steps)
    xa = ca.DM(np.r_[sc.initial_state(), np.zeros(len(sensitivity.COST))])
    hold = ca.DM.zeros(len(manifest.HOLD))
    for i in range(n_steps):
        xa = step(xa, rows[2 * i], rows[2 * i + 1], rows[2 * i + 2], p, hold, h, cp)
    f = ca.Function("chain", [theta], [xa, ca.jacobian(xa, theta)])
    value, jac = f(theta0)
    return np.asarray(value).ravel(), np.asarray(jac)


def test_against_casadi_ad_of_the_step_chain(short):
    n = 150
    sc = short.updated({"integrator": {"t_final": n * short.integrator.h}})
    cp = objectives.cost_parameters(OBJECTIVE, sc)
    result = sensitivity.run(sc, PARAMS, cp)
    value, jac = _casadi_chain_gradient(sc, PARAMS, cp, n)
    nx = len(manifest.STATE)
    np.testing.assert_allclose(result.costs[-1], value[nx:], rtol=1e-12, atol=0)
    scale = np.max(np.abs(jac), axis=1, keepdims=True)
    error = np.abs(np.r_[result.S_final, result.dcosts[-1]] - jac)
    assert np.all(error <= 1e-10 * np.maximum(scale, 1e-300)), np.max(error / np.maximum(scale, 1e-300))


def test_zero_sensitivity_to_a_parameter_the_run_cannot_depend_on(short):
    # plant_m is the inertia of the water's acceleration (only in a current) and the actuators are off
    value = objectives.value_and_gradient(OBJECTIVE, short, ("k1", "plant_m", "actuator_T_u"))
    assert value.gradient[0] != 0
    assert value.gradient[1] == 0 and value.gradient[2] == 0
    assert np.all(value.result.dcosts[..., 1:] == 0) and np.all(value.result.S_final[:, 1:] == 0)


def test_threads_and_groups_give_the_same_numbers(short):
    one = objectives.value_and_gradient(OBJECTIVE, short, PARAMS, threads=1)
    two = objectives.value_and_gradient(OBJECTIVE, short, PARAMS, threads=2)
    np.testing.assert_array_equal(one.gradient, two.gradient)
    alone = objectives.value_and_gradient(OBJECTIVE, short, PARAMS[7:8])  # the same column, in a group of one
    assert alone.gradient[0] == one.gradient[7]


@pytest.mark.parametrize("chunk_steps", [7, 1000, 20000])
def test_chunking_and_the_prepared_rows_change_nothing(short, paper_exact, chunk_steps):
    """Chunks of any length, on 2 threads (each direction group running all chunks on its own) and
    on 1, give the numbers of the default chunking, at the snapshots and at an event."""
    cp = objectives.cost_parameters(OBJECTIVE, short)
    snaps = objectives.snapshot_steps(OBJECTIVE, short)
    ref = sensitivity.run(short, PARAMS, cp, snapshot_steps=snaps, threads=1)
    for threads in (1, 2):
        got = sensitivity.run(short, PARAMS, cp, snapshot_steps=snaps, threads=threads, chunk_steps=chunk_steps)
        np.testing.assert_array_equal(got.dcosts, ref.dcosts)
        np.testing.assert_array_equal(got.costs, ref.costs)
    sc = paper_exact.updated({"integrator": {"t_final": 2.0}})
    cp = objectives.cost_parameters(objectives.parse("det_margin"), sc)
    ref = sensitivity.run(sc, PARAMS, cp, threads=1)
    got = sensitivity.run(sc, PARAMS, cp, threads=2, chunk_steps=chunk_steps)
    assert got.event == ref.event == "decoupling_singularity" and got.steps_done == ref.steps_done
    np.testing.assert_array_equal(got.S_final, ref.S_final)


def test_sampled_hold_compiled_against_in_process_and_differences(short):
    sc = short.updated({"integrator": {"t_final": 2.0, "sample_period": 0.05}})
    cp = objectives.cost_parameters(OBJECTIVE, sc)
    names = ("k1", "A_u")  # parameters whose 2-s effect stands well above the noise of differences
    compiled = sensitivity.run(sc, names, cp)
    in_process = sensitivity.run(sc, names, cp, backend="casadi")
    np.testing.assert_allclose(compiled.dcosts, in_process.dcosts, rtol=1e-12, atol=1e-300)
    np.testing.assert_allclose(compiled.S_final, in_process.S_final, rtol=1e-12, atol=1e-14)
    # the hold carries the sensitivity of the held command: the costs' derivatives match differences
    theta = np.array([sc.param_vector()[manifest.PARAM.index(n)] for n in names])
    for i in range(len(names)):
        eps = 1e-5 * theta[i]
        c = []
        for sign in (1, -1):
            t = theta.copy()
            t[i] += sign * eps
            c.append(sensitivity.run(sc, names, cp, p=_at(sc, names, t)).costs[-1])
        fd = (c[0] - c[1]) / (2 * eps)
        exact = compiled.dcosts[-1][:, i]
        assert np.all(np.abs(fd - exact) <= 1e-5 * np.maximum(np.abs(exact), 1e-2 * np.max(np.abs(exact)))), (fd, exact)


def test_tied_and_unknown_parameters():
    seeds = sensitivity.seed_matrix(["B_u"])
    assert seeds[0, manifest.PARAM.index("B_u")] == seeds[0, manifest.PARAM.index("D_u")] == 1
    with pytest.raises(ArgumentError, match="tied"):
        sensitivity.seed_matrix(["D_u"])
    with pytest.raises(ArgumentError, match="unknown parameter"):
        sensitivity.seed_matrix(["k9"])


def test_unsupported_variant_is_a_clear_error():
    sc = auvsim.load_scenario("paper_remedied").updated({"controller": {"virtual_rates": "eq47"}})
    with pytest.raises(ArgumentError, match="no sensitivity kernels"):
        sensitivity.run(sc, ("k1",), np.zeros(len(sensitivity.COST_PARAMS)))


@pytest.mark.parametrize("text, message", [
    ("tracking=1,__import__('os')", "unknown term"),
    ("tracking=1e", "not a finite non-negative number"),
    ("tracking=-1", "not a finite non-negative number"),
    ("tracking,tracking", "given twice"),
    ("", "expected name"),
])
def test_objective_text_is_parsed_not_evaluated(text, message):
    with pytest.raises(ArgumentError, match=message):
        objectives.parse(text)


def test_objective_parse():
    obj = objectives.parse("corner_pnorm = 2, input_energy=0.5e-1")
    assert obj.weights == (("corner_pnorm", 2.0), ("input_energy", 0.05))


def test_generated_kernels_are_built_and_described():
    repo = Path(__file__).resolve().parent.parent
    data = json.loads((repo / "generated" / "sensitivity_manifest.json").read_text())
    assert data == sensitivity.load_manifest(), "the installed sensitivity manifest differs from generated/"
    meson = (repo / "generated" / "meson.build").read_text()  # the generated C each extension compiles
    assert "generated_sensitivity_sources" in (repo / "meson.build").read_text()
    sources = meson.split("generated_sensitivity_sources = ")[1]
    for name, entry in data["variants"].items():
        source = repo / "generated" / entry["source"]
        assert hashlib.sha256(source.read_bytes()).hexdigest() == entry["source_sha256"]
        assert f"'{entry['source']}'" in sources, f"generated/meson.build does not compile {entry['source']}"
        tangent = repo / "generated" / entry["tangent_source"]
        assert hashlib.sha256(tangent.read_bytes()).hexdigest() == entry["tangent_source_sha256"]
        assert f"'{entry['tangent_source']}'" in sources, f"generated/meson.build does not compile {tangent.name}"
    assert sensitivity.get_kernels("compiled").evaluate is not None


def test_direction_groups():
    lanes = sensitivity.LANES
    assert sensitivity.direction_groups(10, 1) == [list(range(10))]
    groups = sensitivity.direction_groups(10, 2)
    assert [c for g in groups for c in g] == list(range(10)) and len(groups) == 2
    assert all(len(g) % lanes == 0 for g in groups[:-1])  # whole vectors of lanes, the last one may be partial
    assert sensitivity.direction_groups(3, 4) == [[0, 1, 2]]  # one vector: one group, whatever the threads
    with pytest.raises(ArgumentError, match="threads"):
        sensitivity.direction_groups(3, 0)


def _builds():
    """The tangent builds this machine runs (the baseline always; AVX2 where the CPU has it)."""
    compiled = sensitivity.get_kernels("compiled")
    current = compiled.tangent_build()
    builds = ["generic"]
    try:
        compiled.tangent_build("avx2")
        builds.append("avx2")
    except ValueError:
        pass
    finally:
        compiled.tangent_build(current)
    return builds


@pytest.mark.parametrize("variant", sensitivity.variant_names())
@pytest.mark.parametrize("kind", ["sens_tangent", "control_tangent"])
def test_tangent_kernels_compiled_against_casadi(kind, variant):
    """Each lane of a compiled tangent kernel, fed the compiled nominal kernel's partials, gives the
    one-direction CasADi JVP it was split from (derivation/tangent_c.py) at seeded random points,
    bit for bit, and both builds give the same bits; for every variant with kernels, at points near
    the start of a scenario that flies it (in its family's layouts)."""
    short = sensitivity_scenario(variant)
    vectors = short.layouts
    rng = np.random.default_rng(np.random.SeedSequence(1600))
    vi = sensitivity.variant_names().index(variant)
    fs = sensitivity.casadi_functions(variant)
    source, nominal_kind, seed_index = {"sens_tangent": ("sens_step", "sens_nominal", (1, 7, 9)),
                                        "control_tangent": ("sens_control", "control_nominal", (1, 5, 6))}[kind]
    jvp, nominal = fs[source], fs[nominal_kind]
    compiled = sensitivity.get_kernels("compiled")
    exo = short.exo([0.0, 0.005, 0.01])
    lanes = sensitivity.LANES
    for trial in range(3):
        x = short.initial_state() + rng.normal(0, 0.2, len(vectors.state))
        values = {"xa": np.r_[x, rng.uniform(0, 1, len(sensitivity.COST))], "x": x, "exo0": exo[0], "exo": exo[0],
                  "exo_half": exo[1], "exo1": exo[2], "p": short.param_vector() * rng.uniform(0.8, 1.2, len(vectors.param)),
                  "hold": np.r_[1.0, rng.normal(0, 50, len(vectors.hold) - 1)], "h": np.array([0.01]),
                  "cp": objectives.cost_parameters(OBJECTIVE, short)}
        inputs = [np.ascontiguousarray(values[nominal.name_in(i)]) for i in range(nominal.n_in())]
        outputs = [np.empty(nominal.numel_out(j)) for j in range(nominal.n_out())]
        compiled.evaluate(vi, sensitivity.KIND_INDEX[nominal_kind], inputs, outputs)
        for got, want in zip(outputs, nominal.call(inputs)):
            np.testing.assert_array_equal(got, np.asarray(want).ravel())
        seeds = [rng.normal(0, 1, (jvp.numel_in(i), lanes)) for i in seed_index]
        results = {}
        for build in _builds():
            out = np.empty((jvp.numel_out(1), lanes))
            compiled.evaluate_tangent(vi, sensitivity.TANGENT_INDEX[kind], outputs[-1], seeds, [out], build)
            results[build] = out
        for lane in range(lanes):
            args = []
            for i in range(jvp.n_in()):
                args.append(seeds[seed_index.index(i)][:, lane] if i in seed_index else values[jvp.name_in(i)])
            called = [np.asarray(r).ravel() for r in jvp.call(args)]
            for build, out in results.items():
                np.testing.assert_array_equal(out[:, lane], called[1], err_msg=f"{build} lane {lane}")
            # the nominal kernel's outputs are the JVP's own (the split rebuilt them from its algorithm)
            for got, want in zip(outputs[:-1], [c for j, c in enumerate(called) if j != 1]):
                np.testing.assert_array_equal(got, want)
        if kind == "sens_tangent":  # and the plain augmented step's, which the adjoint's forward pass takes
            plain = [np.empty(jvp.numel_out(0)), np.empty(jvp.numel_out(2))]
            compiled.evaluate(vi, sensitivity.KIND_INDEX["aug_step"], inputs, plain)
            for got, want in zip(outputs[:-1], plain):
                np.testing.assert_array_equal(got, want)


def test_both_tangent_builds_give_the_same_run(short):
    builds = _builds()
    if len(builds) < 2:
        pytest.skip("this CPU has no AVX2: only the baseline build runs")
    compiled = sensitivity.get_kernels("compiled")
    cp = objectives.cost_parameters(OBJECTIVE, short)
    current = compiled.tangent_build()
    runs = {}
    try:
        for build in builds:
            compiled.tangent_build(build)
            runs[build] = sensitivity.run(short, PARAMS, cp, threads=2)
    finally:
        compiled.tangent_build(current)
    np.testing.assert_array_equal(runs["generic"].dcosts, runs["avx2"].dcosts)
    np.testing.assert_array_equal(runs["generic"].S_final, runs["avx2"].S_final)
    with pytest.raises(ValueError, match="not available"):
        compiled.tangent_build("sse9")


# --- the adjoint (reverse mode, docs/tuning.md §8) ------------------------------------------------
def _both(objective, sc, names, **kw):
    forward = objectives.value_and_gradient(objective, sc, names, **kw)
    adjoint = objectives.value_and_gradient(objective, sc, names, mode="adjoint", **kw)
    assert adjoint.value == forward.value and adjoint.terms == forward.terms  # the same forward run
    return forward, adjoint


def _assert_same_gradient(forward, adjoint, rtol=1e-9):
    g, a = forward.gradient, adjoint.gradient
    scale = np.max(np.abs(g))
    assert scale > 0
    assert np.all(np.abs(a - g) <= rtol * np.maximum(np.abs(g), 1e-6 * scale)), (a, g)


@pytest.mark.parametrize("point", [0, 1])
def test_adjoint_gradient_equals_the_forward_one(short, point):
    rng = np.random.default_rng(np.random.SeedSequence(1400 + point))
    base = np.array([short.param_vector()[manifest.PARAM.index(n)] for n in PARAMS])
    theta = base * (1 if point == 0 else rng.uniform(0.8, 1.25, size=base.size))
    forward, adjoint = _both(OBJECTIVE, short, PARAMS, p=_at(short, PARAMS, theta))
    assert forward.completed and adjoint.result.dcosts is None
    np.testing.assert_array_equal(adjoint.result.x_final, forward.result.x_final)
    _assert_same_gradient(forward, adjoint)


def test_adjoint_and_threads_under_a_disturbance_that_changes_every_row(short):
    """A Gauss-Markov and sinusoidal disturbance: the water's rows differ at every row (the split
    chunks carry them), in forward mode on 1 and 2 threads and in the adjoint."""
    sc = short.updated({"disturbance": {"gauss_markov_std": [5.0, 2.0, 2.0, 0.5, 0.5],
                                        "sinusoid_amplitude": [5.0, 0.0, 0.0, 0.0, 1.0]}})
    assert auvsim.core.exogenous.ExoRows(sc, 100).chunk(10, 50).env.ndim == 2
    objective = objectives.parse("tracking=1,corner_pnorm=1,input_energy=0.2")
    names = ("k1", "k2", "c_u", "A_u", "B_q", "k3")
    forward, adjoint = _both(objective, sc, names)
    _assert_same_gradient(forward, adjoint)
    two = objectives.value_and_gradient(objective, sc, names, threads=2)
    np.testing.assert_array_equal(two.gradient, forward.gradient)


def test_adjoint_through_the_zero_order_hold(short):
    sc = short.updated({"integrator": {"t_final": 6.0, "sample_period": 0.05}})
    forward, adjoint = _both(objectives.parse("tracking=1,input_energy=0.5"), sc, PARAMS)
    _assert_same_gradient(forward, adjoint)


def test_adjoint_of_a_run_an_event_ended(paper_exact):
    sc = paper_exact.updated({"integrator": {"t_final": 2.0}})
    forward, adjoint = _both(objectives.parse("tracking=1,det_margin=1"), sc, ("k1", "k2", "B_q", "c_u"))
    assert adjoint.result.event == forward.result.event == "decoupling_singularity"
    _assert_same_gradient(forward, adjoint)


def test_adjoint_of_a_run_that_ends_inside_the_shaped_start(short):
    """The backward sweep over a chunk the run ended in reads only the rows of the steps it did (the chunk's
    blend weights cover more rows: the shaped start outlasts the run)."""
    sc = auvsim.load_scenario("paper_remedied").updated({"events": {"theta_limit_deg": 0.2},
                                                           "integrator": {"t_final": 40.0}})
    forward, adjoint = _both(objectives.parse("tracking=1,input_energy=0.5"), sc, ("k1", "k2", "A_u"))
    assert adjoint.result.event == forward.result.event == "theta_limit"
    assert adjoint.result.t_end < sc.reference.initial_blend_time
    _assert_same_gradient(forward, adjoint)


def test_the_loops_take_named_integers_and_refuse_sensors(short):
    """NumPy integers are integers; a settings vector with sensors is refused (the sensitivity variants see
    the true state); an unknown keyword is refused by the in-process twin as by C."""
    kernels = sensitivity.get_kernels("compiled")
    u = sensitivity._Setup(short, ("k1",), objectives.cost_parameters(OBJECTIVE, short), None, ())
    (first, n, exo), = u.plan(20)[:1]
    args = dict(u.loop_arguments(np.int64(first), np.int64(n), exo), directions=np.int64(1), xa=u.x0.copy(),
                Sa=np.zeros(len(u.x0)), hold=u.run.initial_hold.copy(), Shold=np.zeros(len(u.run.initial_hold)),
                dp=sensitivity.seed_matrix(("k1",))[0].copy(), det_prev=np.zeros(1))
    assert kernels.sens_rollout(**args) == (n, 0)
    sensing = u.run.settings.copy()
    sensing[manifest.LOOP.index("n_sensors")] = 1.0
    with pytest.raises(ValueError, match="sensitivity loops have none"):
        kernels.sens_rollout(**dict(args, settings=sensing))
    with pytest.raises(TypeError, match="n_steps: expected an integer"):
        kernels.sens_rollout(**dict(args, n_steps=2.0))
    with pytest.raises(TypeError, match="unexpected keyword argument 'rowz'"):
        sensitivity.CasadiKernels().sens_rollout(**dict(args, rowz=None))


def test_adjoint_chunks_and_weights(short):
    cp = objectives.cost_parameters(OBJECTIVE, short)
    snaps = objectives.snapshot_steps(OBJECTIVE, short)

    def weights_of(result):
        return objectives.cost_weights(OBJECTIVE, short, result)

    _, _, ref = sensitivity.adjoint(short, PARAMS, cp, weights_of, snapshot_steps=snaps)
    _, _, chunked = sensitivity.adjoint(short, PARAMS, cp, weights_of, snapshot_steps=snaps, chunk_steps=7)
    np.testing.assert_allclose(chunked, ref, rtol=1e-13, atol=0)
    # the weights are the objective's derivative wrt the snapshot costs: the forward gradient through them
    result = sensitivity.run(short, PARAMS, cp, snapshot_steps=snaps)
    value, weights = objectives.cost_weights(OBJECTIVE, short, result)
    want = objectives.evaluate(OBJECTIVE, short, result).gradient
    # (the same terms summed in another order: rounding of the differences of cumulative costs)
    np.testing.assert_allclose(np.einsum("sc,scp->p", weights, result.dcosts), want, rtol=1e-10,
                               atol=1e-12 * np.max(np.abs(want)))
    with pytest.raises(ArgumentError, match="weights"):
        sensitivity.adjoint(short, PARAMS, cp, lambda r: (None, np.zeros(3)), snapshot_steps=snaps)
    with pytest.raises(ArgumentError, match="compiled"):
        sensitivity.adjoint(short, PARAMS, cp, weights_of, backend="casadi")
    with pytest.raises(ArgumentError, match="gradient mode"):
        objectives.value_and_gradient(OBJECTIVE, short, PARAMS, mode="backward")


@pytest.mark.parametrize("variant", ["remedy_bio", "remus100_fins_remedy_bio", "remus100_fins_pvs_autopilots"])
@pytest.mark.parametrize("kind", ["sens_nominal", "control_nominal", "aug_step", "adj_step", "adj_control"])
def test_reverse_kernels_compiled_against_casadi(kind, variant):
    """The generated C of the reverse-mode kernels and of the forward mode's nominal kernels against
    the same CasADi functions, at seeded random points (state, hold, parameters and adjoint seeds), on
    both plants."""
    short = sensitivity_scenario(variant)
    vectors = short.layouts
    rng = np.random.default_rng(np.random.SeedSequence(1500))
    vi = sensitivity.variant_names().index(short.variant)
    f = sensitivity.casadi_functions(short.variant)[kind]
    compiled, in_process = sensitivity.get_kernels("compiled"), sensitivity.get_kernels("casadi")
    exo = short.exo([0.0, 0.005, 0.01, 5.0])
    for trial in range(5):
        inputs = []
        for i in range(f.n_in()):
            name = f.name_in(i)
            if name.startswith("exo"):
                inputs.append(np.ascontiguousarray(exo[{"exo0": 0, "exo_half": 1, "exo1": 2, "exo": 3}[name]]))
            elif name == "p":
                inputs.append(short.param_vector() * rng.uniform(0.8, 1.2, len(vectors.param)))
            elif name == "h":
                inputs.append(np.array([0.01]))
            elif name == "cp":
                inputs.append(objectives.cost_parameters(OBJECTIVE, short))
            elif name in ("xa", "x"):
                x = short.initial_state() + rng.normal(0, 0.2, len(vectors.state))
                inputs.append(np.r_[x, rng.uniform(0, 1, len(sensitivity.COST))] if name == "xa" else x)
            elif name == "hold":
                inputs.append(np.r_[1.0, rng.normal(0, 50, f.size1_in(i) - 1)])
            else:  # the adjoint seeds lam, mu
                inputs.append(rng.normal(0, 1, f.size1_in(i)))
        out_c = [np.empty(f.size1_out(j)) for j in range(f.n_out())]
        out_p = [np.empty(f.size1_out(j)) for j in range(f.n_out())]
        compiled.evaluate(vi, sensitivity.KIND_INDEX[kind], inputs, out_c)
        in_process.evaluate(vi, sensitivity.KIND_INDEX[kind], inputs, out_p)
        for a, b in zip(out_c, out_p):
            np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12 * max(1.0, np.max(np.abs(b))))
