"""A scenario that flies each variant with sensitivity kernels (derivation/sensitivity.py), for the tests
of the kernels on both plants (tests/test_sensitivity.py, tests/test_sensitivity_families.py)."""

import auvsim

#: A scenario flying each variant with sensitivity kernels (derivation/sensitivity.py): a built-in, and the
#: changes that select the variant's family (tests/test_sensitivity_families.py checks that it
#: names every variant).
SENSITIVITY_SCENARIOS = {
    "exact_bio": ("paper_exact", {}),
    "remedy_bio": ("paper_remedied", {}),
    "remedy_linear": ("paper_remedied", {"controller": {"regulator": "linear"}}),
    **{family: (f"paper_{family}", {}) for family in ("los_pid", "ilos_pid", "alos_smc")},
    "remus100_fins_remedy_bio": ("remus100_fins_rounded", {}),
    **{f"remus100_fins_{family}": ("remus100_fins_rounded", {"controller": {"family": family}})
       for family in ("los_pid", "ilos_pid", "alos_smc", "pvs_autopilots")},
}


def sensitivity_scenario(variant, t_final=None):
    """The scenario of :data:`SENSITIVITY_SCENARIOS` that flies ``variant`` (cut to ``t_final`` seconds)."""
    name, changes = SENSITIVITY_SCENARIOS[variant]
    sc = auvsim.load_scenario(name).updated(changes)
    if t_final is not None:
        sc = sc.updated({"integrator": {"t_final": t_final}})
    if sc.variant != variant:
        raise ValueError(f"{name} with {changes} flies {sc.variant}, not {variant}")
    return sc
