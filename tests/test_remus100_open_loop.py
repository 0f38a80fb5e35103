"""The REMUS 100 plant in open loop against what Fossen and Prestero publish (docs/remus100.md §8), and, where
an MSS checkout and Octave are present, against Fossen's own remus100.m."""

from __future__ import annotations

import math
import os
import shutil
import subprocess

import numpy as np
import pytest
from remus100_functions import DEFAULT, P0, functions, pvec, rel, simulate


@pytest.fixture(scope="module")
def cas():
    return functions()


# --- open loop against what is published -----------------------------------------------------

@pytest.fixture(scope="module")
def cruise(cas):
    """Straight run from 1 m/s at the rated 1525 rpm, fins at zero, 150 s (h = 0.05 s)."""
    x0 = np.array([0, 0, 0, 0, 0, 0, 1.0, 0, 0, 0, 0, 0])
    return simulate(cas["rk4_act"], x0, [1525.0, 0.0, 0.0], P0, 0.05, 150.0)


def test_steady_speed_at_rated_shaft_speed(cruise):
    """MSS remus100.m l.4-5: 'The maximum speed of 2.5 m/s is obtained when the propeller runs at
    1525 rpm in zero currents.' Tolerance 0.05 m/s, half a unit of the stated last digit; the
    model gives 2.540 m/s (Fossen's own remus100.m, run in GNU Octave, 2.5396 m/s)."""
    u = cruise[6]
    assert abs(u[-1] - u[-200]) < 1e-4                    # settled
    assert abs(u[-1] - 2.5) <= 0.05
    # the propeller's torque rolls the vehicle until W BG sin(phi) balances K_prop / 10
    assert 0.5 < math.degrees(cruise[3, -1]) < 1.5


def test_turning_circle_at_fixed_rudder(cas, cruise):
    """Rudder 15 deg at 1525 rpm from the straight run: a steady turn to starboard (positive
    delta_r gives a positive yaw moment, MSS remus100.m l.240, l.252). No published turning
    circle of Fossen's model was found; the radius is held against this model's own steady-turn
    relation U / r and against the circle fitted to the path (MARKED: model-internal), and is
    reported with Prestero's in docs/remus100.md §8."""
    X = simulate(cas["rk4_act"], cruise[:, -1], [1525.0, math.radians(15), 0.0], P0, 0.02, 120.0)
    tail = X[:, -1500:]                                    # the last 30 s
    U, r = np.hypot(tail[6], tail[7]), tail[11]
    assert np.ptp(r) < 1e-4 * np.mean(r) and np.mean(r) > 0
    R_turn = np.mean(U) / np.mean(r)
    A = np.c_[2 * tail[0], 2 * tail[1], np.ones(tail.shape[1])]
    c = np.linalg.lstsq(A, tail[0] ** 2 + tail[1] ** 2, rcond=None)[0]
    assert math.sqrt(c[2] + c[0] ** 2 + c[1] ** 2) == pytest.approx(R_turn, rel=2e-3)
    assert 15.0 < R_turn < 25.0                            # 18.3 m (docs/remus100.md §8)


def test_tightest_turn_at_the_reference_speed(cas):
    """The REMUS's tightest steady turn at the Section 5 reference's 1 m/s: 602.5 rpm (1 m/s straight
    ahead), then the rudder at its 20 deg limit. Radius U / r = 18.9 m, which is why the right-angle
    corners cannot be flown within 2 m and the rounded reference uses 25 m (docs/remus100_study.md
    §1; MARKED: model-internal regression, no published value at this speed)."""
    x0 = simulate(cas["rk4_act"], np.r_[np.zeros(6), 1.0, np.zeros(5)], [602.5, 0.0, 0.0], P0, 0.05, 150.0)[:, -1]
    assert abs(x0[6] - 1.0) < 1e-3
    X = simulate(cas["rk4_act"], x0, [602.5, math.radians(20), 0.0], P0, 0.05, 200.0)
    tail = X[:, -400:]
    U, r = np.hypot(tail[6], tail[7]), tail[11]
    assert np.ptp(r) < 1e-3 * np.mean(r) and np.mean(r) > 0
    assert np.mean(U) / np.mean(r) == pytest.approx(18.9, abs=0.05)
    assert math.degrees(np.mean(r)) == pytest.approx(2.95, abs=0.01)


def test_pitch_response_to_a_stern_plane_step(cas):
    """MSS remus100.m revision 2024-06-23: 'A positive delta_s will result in a negative pitch'.
    Stern planes -4 deg at 900 rpm (1.50 m/s): the bow rises and settles where the fins' moment
    equals the restoring moment, theta = asin(-x_s k_s delta_s / (W z_g)) (MARKED: the closed
    form of this model, not a published number; Prestero's step is in docs/remus100.md §8)."""
    x0 = simulate(cas["rk4_act"], np.r_[np.zeros(6), 1.0, np.zeros(5)], [900.0, 0.0, 0.0], P0, 0.05, 150.0)[:, -1]
    assert abs(x0[6] - 1.50) < 0.01
    out = {}
    for deg in (-4.0, 4.0):
        X = simulate(cas["rk4_act"], x0, [900.0, 0.0, math.radians(deg)], P0, 0.01, 40.0)
        out[deg] = X
        u, w, theta = X[6, -1], X[8, -1], X[4, -1]
        k_s = 0.5 * DEFAULT["rho"] * (u ** 2 + w ** 2) * DEFAULT["A_stern"] * DEFAULT["CL_stern"]
        balance = DEFAULT["x_stern"] * k_s * math.radians(deg) / (DEFAULT["m"] * DEFAULT["g"] * DEFAULT["z_g"])
        # exact at an equilibrium without roll; the propeller's 0.4 deg of roll adds a slow turn
        assert math.sin(theta) == pytest.approx(balance, rel=1e-4)
        assert abs(X[10, -1]) < 1e-6
    assert out[-4.0][4, -1] > 0 > out[4.0][4, -1]
    assert math.degrees(out[-4.0][4, 100]) == pytest.approx(1.32, abs=0.02)   # 1 s after the step
    assert math.degrees(out[-4.0][4, -1]) == pytest.approx(5.52, abs=0.02)


# --- against Prestero's REMUS: the model disagrees, and the tests say so ---------------------------
# Prestero2001's numbers as transcribed in docs/remus100.md §4.3 and §8 (read off his Chapter 8
# figures of field data and of his model). Tolerance 20 %: the reading of a figure and his own model's
# fit to the field data are of that order. Fossen's coefficients are not Prestero's (docs/remus100.md
# §4.3: drag 3.8 times, fins half as effective, no Munk moments), so these checks FAIL, and are marked
# as expected failures (strict: should the model ever agree, the mark must go and the docs change).

PRESTERO_TOLERANCE = 0.20


@pytest.fixture(scope="module")
def cruise_139(cas):
    """Straight run at 835 rpm: the REMUS settles at Prestero's 1.39 m/s of his turning trial."""
    x0 = np.r_[np.zeros(6), 1.0, np.zeros(5)]
    X = simulate(cas["rk4_act"], x0, [835.0, 0.0, 0.0], P0, 0.05, 150.0)
    assert abs(X[6, -1] - 1.39) < 0.01
    return X[:, -1]


def _steady_turn(cas, x0, rudder_deg):
    X = simulate(cas["rk4_act"], x0, [835.0, math.radians(rudder_deg), 0.0], P0, 0.05, 150.0)
    tail = X[:, -400:]
    return float(np.mean(tail[11])), float(np.mean(np.hypot(tail[6], tail[7])) / np.mean(tail[11]))


@pytest.mark.xfail(strict=True, reason="Fossen's REMUS 100 turns 6.4 times slower than Prestero's "
                   "(docs/remus100.md §8): half the fin lift, linear yaw damping M66/1 s, no Munk moment")
def test_turn_at_4_deg_of_rudder_against_prestero(cas, cruise_139):
    """Prestero2001 Figs. 8-1 to 8-3: rudder 4 deg at 1.39 m/s, steady yaw rate 9.0 deg/s (radius 8.8 m)."""
    r, radius = _steady_turn(cas, cruise_139, 4.0)
    assert r > 0                                                   # starboard for delta_r > 0 (Fossen's sign)
    assert math.degrees(r) == pytest.approx(9.0, rel=PRESTERO_TOLERANCE)   # measured: 1.40 deg/s


def test_turn_at_4_deg_of_rudder_is_what_docs_report(cas, cruise_139):
    """The measured side of the row above, as docs/remus100.md §8 reports it (MARKED: model-internal)."""
    r, radius = _steady_turn(cas, cruise_139, 4.0)
    assert math.degrees(r) == pytest.approx(1.40, abs=0.01) and radius == pytest.approx(56.9, abs=0.5)


@pytest.mark.xfail(strict=True, reason="Prestero's REMUS pitches up without bound through his Munk moment; "
                   "Fossen's zeroes it and settles at 5.5 deg on the restoring moment (docs/remus100.md §8)")
def test_pitch_response_to_a_stern_plane_step_against_prestero(cas):
    """Prestero2001 Figs. 8-6 to 8-10: stern planes -4 deg at 1.50 m/s: pitch 15.5 deg after 3 s."""
    x0 = simulate(cas["rk4_act"], np.r_[np.zeros(6), 1.0, np.zeros(5)], [900.0, 0.0, 0.0], P0, 0.05, 150.0)[:, -1]
    X = simulate(cas["rk4_act"], x0, [900.0, 0.0, math.radians(-4.0)], P0, 0.01, 3.0)
    assert math.degrees(X[4, -1]) == pytest.approx(15.5, rel=PRESTERO_TOLERANCE)   # measured: 4.24 deg


# --- optional: against Fossen's own remus100.m --------------------------------------------------

MSS = os.environ.get("AUVSIM_MSS_DIR")


@pytest.mark.skipif(not (MSS and shutil.which("octave-cli")),
                    reason="set AUVSIM_MSS_DIR to an MSS checkout and install GNU Octave to run")
def test_against_fossens_remus100_in_octave(cas, tmp_path):
    """MSS remus100.m run in Octave, with the departures of docs/remus100.md §2 D1-D2 applied to a
    temporary copy (Hoerner cross-flow, the through-water speed in the propeller's advance speed
    and in the surge damping's decay) and the cross-flow density 1025 of crossFlowDrag.m."""
    src = open(os.path.join(MSS, "CRAFT", "AUV", "models", "remus100.m")).read()
    src = (src.replace("function [xdot,U,M] = remus100(", "function [xdot,U,M] = remus100_copy(")
           .replace("'cylinder'", "'Hoerner'").replace("Va = 0.944 * U;", "Va = 0.944 * U_r;")
           .replace("exp(-3 * U_g)", "exp(-3 * U_r)"))
    (tmp_path / "remus100_copy.m").write_text(src)
    rng = np.random.default_rng(3)
    rows = []
    for i in range(60):
        still = i < 30
        att = np.zeros(3) if not still else rng.uniform(-0.6, 0.6, 3)
        rates = np.r_[0, 0, rng.uniform(-0.5, 0.5)] if not still else rng.uniform(-0.5, 0.5, 3)
        rows.append(np.r_[rng.uniform(0.2, 2.5), rng.uniform(-0.4, 0.4, 2), rates, rng.uniform(-9, 9, 3),
                          att[:2], rng.uniform(-3, 3), rng.uniform(-0.3, 0.3, 2), rng.uniform(-1500, 1500),
                          0.0 if still else rng.uniform(0, 0.8), rng.uniform(-3, 3)])
    np.savetxt(tmp_path / "pts.txt", np.array(rows))
    (tmp_path / "go.m").write_text(
        f"addpath(genpath('{MSS}')); addpath('{tmp_path}'); P = load('{tmp_path}/pts.txt');\n"
        "out = zeros(size(P,1), 12);\nfor i = 1:size(P,1)\n"
        "  out(i,:) = remus100_copy(P(i,1:12)', P(i,13:15)', P(i,16), P(i,17), 0)';\nend\n"
        f"save('-ascii', '-double', '{tmp_path}/out.txt', 'out');\n")
    subprocess.run(["octave-cli", "--no-gui", "-q", str(tmp_path / "go.m")], check=False, capture_output=True)
    ref = np.loadtxt(tmp_path / "out.txt")
    v = dict(DEFAULT)
    v["Cd_crossflow"] *= 1025 / 1026
    p = pvec(v)
    worst = 0.0
    for row, fos in zip(rows, ref):
        s = np.r_[row[6:12], row[0:6]]
        cur = np.array([row[15] * math.cos(row[16]), row[15] * math.sin(row[16]), 0.0])
        nu_r = np.array(cas["nu_r"](s, cur)).ravel()
        forces = np.array(cas["act"]([row[14], row[12], row[13]], nu_r, p)).ravel()
        mine = np.array(cas["rhs"](s, cur, np.zeros(3), np.zeros(3), forces, p)).ravel()
        worst = max(worst, rel(mine, np.r_[fos[6:12], fos[0:6]]))
    assert worst < 1e-10
