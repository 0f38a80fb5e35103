"""The water around the vehicle, as exogenous signals: currents, disturbances, waves, sensor errors.

Everything here is a function of time (and of the reference path, where a
quantity depends on the place: the depth of a sheared current, the wave
field), evaluated in NumPy on the run's half-step grid and handed to the
compiled loop as columns of the exogenous rows (the family's ``exo`` layout): a new
current or sea state never needs regeneration.  Random processes are
seeded from the scenario's ``[scenario] seed`` through
:class:`numpy.random.SeedSequence` (one stream per process), generated in
time order, and the same seed gives the same rows bit for bit whatever the
chunking of the run.  docs/environment.md states the models and their
sources.

Models
------
current
    constant (speed, direction, vertical angle); first-order Gauss-Markov
    speed and direction with limits (Fossen 2021, Sec. 10.3.1: V' + mu V = w,
    exactly discretised, clipped to the limits); a depth profile (linear or
    1/7 power-law shear, at the reference depth); any expression of t.
disturbance
    constant, sinusoids per channel, first-order Gauss-Markov forces, and
    first-order wave loads on surge, heave and pitch from a Pierson-Moskowitz
    or JONSWAP spectrum (N components with seeded phases, deep water, decaying
    with depth as exp(-k z), inertia loads of the water's orbital acceleration
    along the reference path).
sensor errors
    white Gaussian noise plus a first-order Gauss-Markov bias per measured
    channel (the C loop samples and holds them at each sensor's rate).
"""

from __future__ import annotations

import math

import numpy as np

from .. import libm

G = 9.81  # m/s^2

#: Stream keys of the random processes (SeedSequence spawn keys): fixed, so that adding a
#: process never changes another's realisation.
STREAM = {"current_speed": 1, "current_direction": 2, "disturbance": 3, "waves": 4, "noise_white": 5,
          "noise_bias": 6}


#: Sensor groups: the plant states each measures.  Default values are typical of the sensors
#: named (docs/environment.md §3, which cites the ranges of Paull et al., IEEE J. Oceanic Eng.
#: 39(1), 2014, Table I, and the data sheets it summarises).
SENSOR_GROUPS = {
    "position": ("x", "y"),          # USBL or GNSS fix
    "depth": ("z",),                 # pressure sensor
    "attitude": ("theta", "psi"),    # AHRS
    "velocity": ("u", "v", "w"),     # DVL (bottom track)
    "rates": ("q", "r"),             # AHRS gyros
}
#: The sensor groups that can be lost for stretches of a run ([sensors] ``<group>_outages``), and what the
#: navigation figure calls the loss.
OUTAGE_GROUPS = {"position": "fix lost", "velocity": "DVL lost"}
#: The REMUS 100's roll and roll rate, which the paper's 5-DOF vehicle does not have: the AHRS samples roll
#: with its pitch's noise and bias, the gyros the roll rate with the pitch rate's (a three-axis unit rated
#: alike on both tilt axes), each an independent draw (docs/navigation.md §5.7).
SAMPLED_LIKE = {"phi": "theta", "p": "q"}


def rng(seed, process):
    """The random generator of one process of a scenario."""
    return np.random.default_rng(np.random.SeedSequence(entropy=seed, spawn_key=(STREAM[process],)))


class GaussMarkov:
    """First-order Gauss-Markov processes x' = -(x - mean) / T + w on a uniform grid, exactly discretised.

    x_{n+1} = mean + a (x_n - mean) + s sqrt(1 - a^2) xi_n, a = exp(-dt / T), with s the stationary
    standard deviation (Fossen 2021, Sec. 10.3.1 writes the same process as V' + mu V = w with
    mu = 1 / T), computed as a first-order recursive filter.  Limits clip the output (the process
    itself is not reflected).  Values are produced in time order and the last ones kept, so that
    overlapping requests (the row two chunks share) get the same numbers.

    Parameters
    ----------
    generator : numpy.random.Generator
    dt : float
        Grid spacing.
    mean, std, time_constant : array_like (channels,)
    initial : array_like, optional
        The value at grid index 0 (default: the mean).
    low, high : array_like, optional
        Limits of the output.
    """

    def __init__(self, generator, dt, mean, std, time_constant, initial=None, low=-np.inf, high=np.inf):
        self.g = generator
        self.mean = np.atleast_1d(np.asarray(mean, dtype=float))
        self.std = np.asarray(std, dtype=float) * np.ones_like(self.mean)
        tau = np.asarray(time_constant, dtype=float) * np.ones_like(self.mean)
        self.a = libm.exp(-dt / tau)
        self.b = self.std * np.sqrt(1.0 - self.a**2)
        self.low, self.high = low, high
        start = self.mean if initial is None else np.asarray(initial, dtype=float) * np.ones_like(self.mean)
        self.kept = (start - self.mean)[None, :]  # deviations from the mean at grid indices first ..
        self.first = 0

    def samples(self, first, count):
        """Values at grid indices first .. first + count - 1 (first >= the oldest kept index)."""
        from scipy.signal import lfilter  # noqa: PLC0415

        last = first + count
        have = self.first + len(self.kept)
        if last > have:
            n_new = last - have
            xi = self.g.standard_normal((n_new, self.mean.size))
            new = np.empty_like(xi)
            for c in range(self.mean.size):  # y_n = a y_{n-1} + b xi_n, starting from the last kept value
                new[:, c], _ = lfilter([self.b[c]], [1.0, -self.a[c]], xi[:, c], zi=[self.a[c] * self.kept[-1, c]])
            self.kept = np.concatenate([self.kept, new])
        out = np.clip(self.mean + self.kept[first - self.first:last - self.first], self.low, self.high)
        drop = max(0, len(self.kept) - 2)  # keep the last two for the next request's overlap
        self.kept, self.first = self.kept[drop:], self.first + drop
        return out


def direction_vector(speed, direction_deg, vertical_deg):
    """NED velocity of a current of ``speed`` flowing towards ``direction_deg`` (clockwise from north),
    ``vertical_deg`` below the horizontal."""
    d, v = np.radians(direction_deg), np.radians(vertical_deg)
    return np.stack([speed * libm.cos(v) * libm.cos(d), speed * libm.cos(v) * libm.sin(d), speed * libm.sin(v)],
                    axis=-1)


def pierson_moskowitz(omega, hs, tp):
    """Modified Pierson-Moskowitz (ITTC) spectrum S(omega) [m^2 s / rad]; its zeroth moment is Hs^2 / 16."""
    wp = 2 * math.pi / tp
    return 5.0 / 16.0 * hs**2 * wp**4 * libm.power(omega, -5.0) * libm.exp(-1.25 * libm.power(wp / omega, 4.0))


def jonswap(omega, hs, tp, gamma=3.3):
    """JONSWAP spectrum (DNV-RP-C205 Sec. 3.5.5): PM x normalising factor x peak enhancement gamma^r."""
    wp = 2 * math.pi / tp
    sigma = np.where(omega <= wp, 0.07, 0.09)
    r = libm.exp(-((omega - wp) ** 2) / (2 * sigma**2 * wp**2))
    return (1 - 0.287 * math.log(gamma)) * pierson_moskowitz(omega, hs, tp) * libm.power(gamma, r)


class WaveField:
    """A long-crested first-order wave field of N components (deep water), seeded.

    eta(x, t) = sum_i A_i cos(k_i xi - w_i t + phi_i), xi the distance along the wave direction,
    A_i = sqrt(2 S(w_i) dw), k_i = w_i^2 / g, frequencies at the centres of N equal bins over
    [0.3, 5] w_p (the truncated tails hold under 0.5 % of the PM variance), phases uniform.
    """

    def __init__(self, generator, spectrum, hs, tp, direction_deg, n, gamma=3.3):
        wp = 2 * math.pi / tp
        edges = np.linspace(0.3 * wp, 5.0 * wp, n + 1)
        self.omega = 0.5 * (edges[1:] + edges[:-1])
        dw = np.diff(edges)
        s = pierson_moskowitz(self.omega, hs, tp) if spectrum == "pierson_moskowitz" else jonswap(
            self.omega, hs, tp, gamma)
        self.amplitude = np.sqrt(2 * s * dw)
        self.k = self.omega**2 / G
        self.phase = generator.uniform(0.0, 2 * math.pi, n)
        self.beta = math.radians(direction_deg)

    def variance(self):
        """Variance of the surface elevation of this realisation's components: sum A_i^2 / 2."""
        return float(np.sum(self.amplitude**2) / 2)

    def elevation(self, t, x=0.0, y=0.0):
        xi = x * math.cos(self.beta) + y * math.sin(self.beta)
        arg = np.multiply.outer(np.atleast_1d(xi), self.k) - np.multiply.outer(np.atleast_1d(t), self.omega)
        return np.sum(self.amplitude * libm.cos(arg + self.phase), axis=-1)

    def orbital_acceleration(self, t, x, y, z):
        """Water particle accelerations (along the wave direction, down) and the down acceleration's
        gradient along the wave direction, at points (x, y, z) (z down) and times t (arrays, one point per t)."""
        xi = x * math.cos(self.beta) + y * math.sin(self.beta)
        arg = np.multiply.outer(xi, self.k) - np.multiply.outer(t, self.omega) + self.phase
        depth = libm.exp(-np.multiply.outer(np.maximum(z, 0.0), self.k))
        a = self.amplitude * self.omega**2 * depth
        sin, cos = libm.sin(arg), libm.cos(arg)
        horizontal = np.sum(a * sin, axis=-1)
        down = -np.sum(a * cos, axis=-1)
        down_gradient = np.sum(a * self.k * sin, axis=-1)
        return horizontal, down, down_gradient


class Environment:
    """The exogenous columns of one run other than the jet (built from a scenario)."""

    def __init__(self, sc, dt_row):
        seed = sc.scenario.seed
        self.current = sc.current.process(seed, dt_row, sc)
        self.disturbance = sc.disturbance.process(seed, dt_row, sc)
        self.noise = sc.sensors.process(seed, dt_row, sc.layouts.exo.group_names("noise"))
        self.columns = {group: sc.layouts.exo.slice(group) for group in ("disturbance", "current", "current_rate",
                                                                       "current_acceleration", "noise")}
        #: True when every column is the same at all times (no random process, no time dependence)
        self.time_invariant = all(s.time_invariant for s in (self.current, self.disturbance, self.noise))

    def fill(self, out, first_row, t, jet, offset=0):
        """Write the rows first_row .. (times ``t``, reference jet ``jet``) into ``out``, in time order.

        ``offset``: the exogenous column of ``out``'s first column (``out`` may
        hold only the columns after the jet).
        """
        return self._write(out, offset, self.disturbance.rows(first_row, t, jet),
                           self.current.rows(first_row, t, jet), self.noise.rows(first_row, t, jet))

    def fill_deterministic(self, out, t, jet, offset=0):
        """The same columns at any times, with the random processes at their mean."""
        return self._write(out, offset, self.disturbance.deterministic(t, jet), self.current.deterministic(t, jet),
                           self.noise.deterministic(t, jet))

    def _write(self, out, offset, disturbance, current, noise):
        # None: a signal that is zero (still water, no sensors), written as the scalar without an array
        # a current is (value, rate) when it is uniform in space (its rate is the water's acceleration),
        # or (value, rate along the path, acceleration of the water)
        acceleration = current[2] if len(current) > 2 else current[1]
        for group, value in (("disturbance", disturbance), ("current", current[0]), ("current_rate", current[1]),
                             ("current_acceleration", acceleration), ("noise", noise)):
            columns = self.columns[group]
            out[:, columns.start - offset:columns.stop - offset] = 0.0 if value is None else value
        return out


# --- processes built from the scenario's sections -----------------------------------------------------
class _Signal:
    """A signal of the rows: ``rows(first_row, t, jet)`` in time order (random parts advance), and
    ``deterministic(t, jet)`` at any times (random parts at their mean)."""

    #: the same value at all times (then one row stands for every row)
    time_invariant = False

    def rows(self, first_row, t, jet):
        return self.deterministic(t, jet)

    def deterministic(self, t, jet):
        raise NotImplementedError


class _Zero(_Signal):
    """A signal that is zero: None for each of its ``count`` parts (:meth:`Environment._write` writes 0)."""

    time_invariant = True

    def __init__(self, columns, count=1):
        self.columns, self.count = columns, count

    def deterministic(self, t, jet):
        return None if self.count == 1 else (None, None)


def _reference_depth_and_rate(jet):
    from .references import COLUMN  # noqa: PLC0415

    return jet[:, COLUMN[0][2]], jet[:, COLUMN[1][2]]


class _ConstantCurrent(_Signal):
    time_invariant = True

    def __init__(self, section):
        self.v = direction_vector(section.speed, section.direction_deg, section.vertical_deg)

    def deterministic(self, t, jet):
        return np.broadcast_to(self.v, (len(t), 3)).copy(), np.zeros((len(t), 3))


class _ProfileCurrent(_Signal):
    """Speed V(z) at the reference's depth z_d(t); its rate dV/dz z_d' (the reference's dive)."""

    def __init__(self, section):
        self.s = section
        self.unit = direction_vector(1.0, section.direction_deg, section.vertical_deg)

    def deterministic(self, t, jet):
        z, z_dot = _reference_depth_and_rate(jet)
        d = self.s.water_depth
        fraction = np.clip((d - z) / d, 0.0, 1.0)
        if self.s.shear == "linear":
            speed = self.s.surface_speed * fraction
            slope = np.where((z > 0) & (z < d), -self.s.surface_speed / d, 0.0)
        else:  # 1/7 power law (Soulsby 1997, Dynamics of Marine Sands, Sec. 3.2)
            speed = self.s.surface_speed * libm.power(fraction, 1 / 7)
            with np.errstate(divide="ignore"):
                slope = np.where((z > 0) & (z < d), -self.s.surface_speed / (7 * d) * libm.power(fraction, -6 / 7), 0.0)
        # steady: the water accelerates only by carrying itself down the profile, v_down dV/dz (zero for a
        # horizontal current); the rate along the reference's dive is no acceleration of the water
        return (np.outer(speed, self.unit), np.outer(slope * z_dot, self.unit),
                np.outer(speed * self.unit[2] * slope, self.unit))


class _ExpressionCurrent(_Signal):
    def __init__(self, section):
        import sympy as sp  # noqa: PLC0415

        from .expressions import parse, to_numpy  # noqa: PLC0415

        t = sp.Symbol("t", real=True)
        exprs = [parse(text) for text in (section.n, section.e, section.d)]
        self.value = [to_numpy(e) for e in exprs]
        self.rate = [to_numpy(e.diff(t)) for e in exprs]

    def deterministic(self, t, jet):
        def evaluate(fs):
            return np.column_stack([np.broadcast_to(np.asarray(f(t), dtype=float), t.shape) for f in fs])

        with np.errstate(all="ignore"):
            return evaluate(self.value), evaluate(self.rate)


class _GaussMarkovCurrent(_Signal):
    """Speed and direction as Gauss-Markov processes at the step times (every other row), linear
    between them; the rate is the slope of the step that starts at a row."""

    def __init__(self, section, seed, dt_row):
        self.s = section
        dt_step = 2 * dt_row
        self.speed = GaussMarkov(rng(seed, "current_speed"), dt_step, [section.speed], [section.speed_std],
                                 [section.speed_time_constant], low=section.speed_min, high=section.speed_max)
        self.direction = GaussMarkov(rng(seed, "current_direction"), dt_step, [math.radians(section.direction_deg)],
                                     [math.radians(section.direction_std_deg)], [section.direction_time_constant])
        self.dt_step = dt_step

    def _velocity(self, speed, direction):
        v = math.radians(self.s.vertical_deg)
        return np.column_stack([speed * math.cos(v) * libm.cos(direction), speed * math.cos(v) * libm.sin(direction),
                                speed * math.sin(v) * np.ones_like(direction)])

    def rows(self, first_row, t, jet):
        first_step, last_row = first_row // 2, first_row + len(t) - 1
        n_steps = last_row // 2 - first_step + 2  # one step beyond: the slope of the last one
        steps = self._velocity(self.speed.samples(first_step, n_steps)[:, 0],
                               self.direction.samples(first_step, n_steps)[:, 0])
        row = first_row + np.arange(len(t))
        k = row // 2 - first_step
        odd = (row % 2)[:, None]
        slope = (steps[k + 1] - steps[k]) / self.dt_step
        return steps[k] + odd * 0.5 * (steps[k + 1] - steps[k]), slope

    def deterministic(self, t, jet):
        v = direction_vector(self.s.speed, self.s.direction_deg, self.s.vertical_deg)
        return np.broadcast_to(v, (len(t), 3)).copy(), np.zeros((len(t), 3))


def current_process(section, seed, dt_row, sc):
    """The current signal of a [current] section."""
    kind = section.type
    if kind == "none":
        return _Zero(3, count=2)
    if kind == "constant":
        return _ConstantCurrent(section)
    if kind == "profile":
        return _ProfileCurrent(section)
    if kind == "expression":
        return _ExpressionCurrent(section)
    return _GaussMarkovCurrent(section, seed, dt_row)


class _Disturbance(_Signal):
    """constant + sinusoids + Gauss-Markov + wave loads, on (u, v, w, q, r)."""

    def __init__(self, section, seed, dt_row, sc):
        self.s = section
        self.constant = np.asarray(section.constant, dtype=float)
        self.sinusoids = np.any(np.asarray(section.sinusoid_amplitude) > 0)
        std = np.asarray(section.gauss_markov_std, dtype=float)
        self.gm = GaussMarkov(rng(seed, "disturbance"), dt_row, np.zeros(5), std,
                              section.gauss_markov_time_constant) if np.any(std > 0) else None
        self.waves = None
        if section.waves != "none" and section.significant_height > 0:
            self.waves = WaveField(rng(seed, "waves"), section.waves, section.significant_height,
                                   section.peak_period, section.wave_direction_deg, section.wave_components,
                                   section.jonswap_gamma)
        self.time_invariant = not self.sinusoids and self.gm is None and self.waves is None

    def deterministic(self, t, jet):
        out = np.broadcast_to(self.constant, (len(t), 5)).copy()
        if self.sinusoids:
            s = self.s
            out += np.asarray(s.sinusoid_amplitude) * libm.sin(np.multiply.outer(t, s.sinusoid_frequency)
                                                               + np.asarray(s.sinusoid_phase))
        if self.waves is not None:
            out += self.wave_loads(t, jet)
        return out

    def rows(self, first_row, t, jet):
        out = self.deterministic(t, jet)
        if self.gm is not None:
            out += self.gm.samples(first_row, len(t))
        return out

    def wave_loads(self, t, jet):
        """Surge, heave and pitch loads of the waves along the reference path (docs/environment.md §2).

        Inertia loads of a body small against the wavelength: force = (displaced + added mass) x the
        water's orbital acceleration, moment = -(mass L^2 / 12) x its gradient along the body, in the
        body axes of the reference's heading and pitch.
        """
        from .references import COLUMN  # noqa: PLC0415

        x, y, z = (jet[:, COLUMN[0][a]] for a in range(3))
        horizontal, down, gradient = self.waves.orbital_acceleration(t, x, y, z)
        vx, vy, vz = (jet[:, COLUMN[1][a]] for a in range(3))
        psi = libm.arctan2(vy, vx)
        theta = -libm.arctan(vz / np.maximum(np.hypot(vx, vy), 1e-9))
        relative = self.waves.beta - psi  # wave direction in the vehicle's horizontal frame
        cos_relative, cos_theta, sin_theta = libm.cos(relative), libm.cos(theta), libm.sin(theta)
        a_forward = horizontal * cos_relative  # along the horizontal heading
        a_body_x = a_forward * cos_theta - down * sin_theta
        a_body_z = a_forward * sin_theta + down * cos_theta
        m, L = self.s.wave_inertia_mass, self.s.wave_body_length
        along_body = gradient * cos_relative * cos_theta
        out = np.zeros((len(t), 5))
        out[:, 0] = m * a_body_x
        out[:, 2] = m * a_body_z
        out[:, 3] = -m * L**2 / 12.0 * along_body
        return out


def disturbance_process(section, seed, dt_row, sc):
    return _Disturbance(section, seed, dt_row, sc)


class _Noise(_Signal):
    """White noise plus a Gauss-Markov bias per plant state (zero where the state is not measured), NaN where its
    sensor gives no sample (``[sensors] <group>_outages``): the loop then takes none (docs/navigation.md §7.3)."""

    def __init__(self, section, seed, dt_row, names):
        order = [n[len("noise_"):] for n in names]
        white, bias, tau = np.zeros(len(order)), np.zeros(len(order)), np.ones(len(order))
        for group, states in SENSOR_GROUPS.items():
            for j, name in enumerate(states):
                for i in (k for k, n in enumerate(order) if n == name or SAMPLED_LIKE.get(n) == name):
                    white[i] = getattr(section, f"{group}_std")[j]
                    bias[i] = getattr(section, f"{group}_bias_std")[j]
                    tau[i] = getattr(section, f"{group}_bias_time")
        self.white = white
        self.g = rng(seed, "noise_white")
        self.bias = GaussMarkov(rng(seed, "noise_bias"), dt_row, np.zeros(len(order)), bias, tau)
        self.kept = np.empty((0, len(order)))
        self.first = 0
        #: (group, its columns) of the groups that lose their samples for stretches of the run
        self.outages = [(group, [order.index(n) for n in SENSOR_GROUPS[group] if n in order])
                        for group in OUTAGE_GROUPS if getattr(section, f"{group}_outages")]
        self.section = section

    def _lose(self, out, t):
        for group, columns in self.outages:
            out[np.ix_(self.section.lost(group, t), columns)] = np.nan
        return out

    def deterministic(self, t, jet=None):
        return self._lose(np.zeros((len(t), len(self.white))), t)

    def rows(self, first_row, t, jet=None):
        last = first_row + len(t)
        have = self.first + len(self.kept)
        if last > have:
            new = self.g.standard_normal((last - have, len(self.white))) * self.white
            self.kept = np.concatenate([self.kept, new])
        white = self.kept[first_row - self.first:last - self.first]
        drop = max(0, len(self.kept) - 2)
        self.kept, self.first = self.kept[drop:], self.first + drop
        return self._lose(white + self.bias.samples(first_row, len(t)), t)


def noise_process(section, seed, dt_row, names):
    """The sensors' errors of the plant states whose noise columns are ``names`` (``noise_<state>``)."""
    if not section.enabled:
        return _Zero(len(names))
    return _Noise(section, seed, dt_row, names)
