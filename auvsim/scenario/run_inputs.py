"""Everything the compiled loop needs of a run, built once per scenario: :class:`RunInputs`.

The loop's vectors are in the manifest's layouts of the scenario's variant family: the parameter
vector, the initial state and hold, and the *loop settings* (``derivation/layout.py`` ``LOOP``,
the ``loop`` layout of the manifest): the step, the event checks, the zero-order hold and the
sensors, each entry by name (``AUVSIM_LOOP_*`` in C).  The simulation (:mod:`auvsim.core.simulation`),
the CasADi backend (:mod:`auvsim.core.backend`) and the sensitivity loops
(:mod:`auvsim.tune.sensitivity`) all read this one record, and pass its named entries to the C
entry points as keyword arguments (:meth:`RunInputs.loop_arguments`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import manifest

#: |theta| at which a step has left the model's domain (psi' = r / cos(theta)): the step is rejected.
THETA_DOMAIN = math.pi / 2


@dataclass(frozen=True)
class NavigationInputs:
    """The navigation filter's part of a run (docs/navigation.md §5): its vectors' layouts (the manifest's
    navigation ``filter``, ``record``, ``param``), its settings vector and its vector at step 0 (not started)."""

    layouts: dict
    parameters: np.ndarray
    initial: np.ndarray

    def arguments(self, nav, rec=None):
        """The C loop's keyword arguments of the filter: its vector ``nav`` (updated in place), its settings and
        the recorded rows ``rec`` (or None)."""
        return {"navigation": nav, "navigation_parameters": self.parameters, "rec_navigation": rec}


@dataclass(frozen=True)
class RunInputs:
    """The loop's inputs of one run (read-only arrays; see the module's docstring).

    Attributes
    ----------
    variant : str
        The generated variant; ``variant_index`` its position in the manifest (and in C).
    layouts : auvsim.manifest.FamilyLayouts
        The vector layouts of its family.
    h, t_start : float
        The RK4 step and the time of step 0.
    n_steps : int
        Steps of the horizon; ``hold_every`` steps between the samples of the hold (0: none).
    parameters, initial_state, initial_hold : ndarray
        The parameter vector, the state and the hold at step 0.
    settings : ndarray
        The loop settings (layout ``layouts.loop``).
    navigation : NavigationInputs or None
        The navigation filter's vectors, where ``[navigation]`` is on.
    """

    variant: str
    variant_index: int
    layouts: manifest.FamilyLayouts
    h: float
    t_start: float
    n_steps: int
    hold_every: int
    parameters: np.ndarray
    initial_state: np.ndarray
    initial_hold: np.ndarray
    settings: np.ndarray
    navigation: NavigationInputs | None = None

    def setting(self, name):
        """One entry of the loop settings by name (``"theta_limit"``, ``"hold_every"``, ...)."""
        return float(self.settings[self.layouts.loop.index(name)])

    def loop_arguments(self):
        """The keyword arguments every C loop entry point takes of the run: ``variant`` and ``settings``."""
        return {"variant": self.variant_index, "settings": self.settings}

    def time(self, step):
        """The time of a step: t_start + step h."""
        return self.t_start + step * self.h


def loop_settings(sc):
    """The loop settings vector of a scenario (layout ``sc.layouts.loop``)."""
    L = sc.layouts
    tau = L.hold.slice("tau")
    values = {
        "h": sc.integrator.h,
        "theta_index": L.state.index("theta"), "theta_limit": math.radians(sc.events.theta_limit_deg),
        "theta_domain": THETA_DOMAIN, "det_index": L.step_aux.index("decoupling_det"),
        "det_threshold": sc.events.det_threshold, "det_sign_change": float(sc.events.det_sign_change),
        "hold_every": sc.integrator.hold_every, "hold_flag_index": L.hold.index("hold"), "hold_tau_start": tau.start,
        "control_tau_hold_start": L.control.slice("tau_hold").start, "n_tau": tau.stop - tau.start,
        "n_sensors": 0, "sensor_hold_start": 0, "sensor_state_start": 0, "sensor_noise_start": 0,
        "navigation_filter": 0, "navigation_every": 0, "navigation_raw_start": 0, "navigation_record_start": 0,
        "navigation_record_size": 0, "navigation_force_index": 0, "navigation_force_start": 0,
    }
    plant = L.state.group_names("plant")
    periods = dict.fromkeys(plant, 0)
    if sc.sensors.enabled:
        values.update(n_sensors=len(plant), sensor_hold_start=L.hold.slice("measured").start,
                      sensor_state_start=L.state.slice("plant").start, sensor_noise_start=L.exo.slice("noise").start)
        periods.update({n: p for n, p in sc.sensors.periods(sc.integrator.h).items() if n in periods})
    if sc.navigation.enabled:
        F = manifest.navigation_layouts(L.family)["filter"]
        values.update(navigation_filter=manifest.navigation_filter_number(L.family),
                      navigation_every=sc.navigation.every(periods), navigation_raw_start=F.slice("raw").start,
                      navigation_record_start=F.slice("record").start, navigation_record_size=len(F.group_names("record")),
                      navigation_force_index=L.step_aux.index("tau_u"), navigation_force_start=F.index("force_sum"))
    values.update({f"period_{n}": p for n, p in periods.items()})
    return np.array([float(values[n]) for n in L.loop.names])


def build(sc):
    """The :class:`RunInputs` of a scenario."""
    L = sc.layouts
    hold = np.zeros(len(L.hold))
    if "measuring" in L.hold.names:
        hold[L.hold.index("measuring")] = 1.0 if sc.sensors.enabled else 0.0
    arrays = {"parameters": sc.param_vector(), "initial_state": sc.initial_state(), "initial_hold": hold,
              "settings": loop_settings(sc)}
    for array in arrays.values():
        array.setflags(write=False)
    return RunInputs(variant=sc.variant, variant_index=manifest.variant_index(sc.variant), layouts=L,
                     h=sc.integrator.h, t_start=sc.integrator.t_start, n_steps=sc.integrator.steps,
                     hold_every=sc.integrator.hold_every, navigation=navigation_inputs(sc, arrays["settings"]),
                     **arrays)


def navigation_inputs(sc, settings):
    """The :class:`NavigationInputs` of a scenario (None with ``[navigation]`` off)."""
    if not sc.navigation.enabled:
        return None
    from ..navigation.noise import parameter_vector  # noqa: PLC0415

    layouts = manifest.navigation_layouts(sc.layouts.family)
    every = int(settings[sc.layouts.loop.index("navigation_every")])
    model = dict(zip(sc.layouts.param.names, sc.param_vector()))  # the controller's model: model_* (docs/law.md §5)
    parameters = parameter_vector(sc.navigation.noise(sc.sensors), every * sc.integrator.h, layouts["param"],
                                  model_aided=sc.navigation.filter == "model_aided", model=model)
    initial = np.zeros(len(layouts["filter"]))
    for array in (parameters, initial):
        array.setflags(write=False)
    return NavigationInputs(layouts=layouts, parameters=parameters, initial=initial)
