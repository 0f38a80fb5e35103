"""``auvsim export``: the controller of a scenario as a standalone C99 library, with its plant (docs/export.md).

The folder holds ``include/`` (the two headers: every vector's entries with their units and defaults),
``src/`` (the wrappers and the generated kernels of ``derivation.export``), a Makefile for two static
libraries, ``README.md`` and ``export.json`` (the same description, and the positions of every entry in
the simulation's vectors, which the tests and the FMU builder read).

The kernels are CasADi's C as generated, with one deterministic change: every parameter of a function is
cast to ``void`` at its start, so that the generated code compiles with ``-Wall -Wextra -Werror``
(CasADi's functions take work arrays that some of them do not use).
"""

from __future__ import annotations

import json
import os
import re
import shutil
import tempfile
from importlib import resources
from pathlib import Path
from string import Template

import casadi as ca

from derivation import c_source, codegen
from derivation import export as split

from .. import files
from ..scenario import run_inputs
from . import names
from .errors import ExportError

#: The description of an export in its folder (also what marks a folder as one).
DESCRIPTION = "export.json"
_PREFIX = re.compile(r"[a-z][a-z0-9_]{0,23}")
_DEFINITION = re.compile(r"^((?:static |CASADI_SYMBOL_EXPORT )?[\w ]+?\**\s*\b(\w+))\(([^()]*)\) \{$")


def quiet_unused(source):
    """CasADi's C with every function's parameters cast to ``void`` at its start (see the module's docstring)."""
    out = []
    for line in source.splitlines(keepends=True):
        out.append(line)
        m = _DEFINITION.match(line.rstrip("\n"))
        if m and m.group(3).strip() not in ("", "void"):
            params = [re.findall(r"\w+", part)[-1] for part in m.group(3).split(",")]
            out.append("  " + " ".join(f"(void){n};" for n in params) + "\n")
    return "".join(out)


def check_output(out):
    """The output folder as a Path: absent, empty, or holding an earlier export (which is replaced)."""
    path = Path(out)
    if not str(out).strip():
        raise ExportError("--out: the path is empty")
    if path.exists() and not path.is_dir():
        raise ExportError(f"--out {path}: is an existing file, not a folder")
    if path.is_dir():
        present = sorted(p.name for p in path.iterdir())
        if present and not (path / DESCRIPTION).is_file():
            shown = ", ".join(present[:3]) + (", ..." if len(present) > 3 else "")
            raise ExportError(f"--out {path}: exists and holds other files ({shown}); export into a new or empty "
                              "folder (or one an earlier export wrote)")
    files.check_folder(path.parent if str(path.parent) else Path("."))
    return path


def check_prefix(prefix):
    if not _PREFIX.fullmatch(prefix):
        raise ExportError(f"--prefix {prefix!r}: a C identifier prefix is 1 to 24 lower-case letters, digits and "
                          "underscores, starting with a letter")
    return prefix


def _entries(entries, values, positions):
    return [{"name": e.name, "unit": e.unit, "description": e.description,
             **({"default": float(v)} if v is not None else {}), **({"position": int(j)} if j is not None else {})}
            for e, v, j in zip(entries, values, positions)]


def describe(sc, prefix="auvsim"):
    """What an export of scenario ``sc`` holds (the content of ``export.json``) and its CasADi functions.

    Raises :class:`ExportError` where the scenario's law cannot be exported, saying why."""
    try:
        controller, plant = split.build(sc.variant, prefix)
    except ValueError as exc:
        raise ExportError(f"scenario {sc.name!r}: {exc}") from None
    L = sc.layouts
    x0, p0 = sc.initial_state(), sc.param_vector()
    seen = L.state.group_names("plant")
    ctl = {
        "state": _entries([names.variable(L.state.names[j]) for j in controller.state],
                          [x0[j] for j in controller.state], controller.state),
        "measurement": _entries([names.variable(n) for n in seen], [None] * len(seen),
                                [L.state.index(n) for n in seen]),
        "jet": _entries([names.variable(n) for n in L.jet.names], [None] * len(L.jet), range(len(L.jet))),
        "parameters": _entries(names.parameters(sc, [L.param.names[j] for j in controller.parameters]),
                               [p0[j] for j in controller.parameters], controller.parameters),
        "command": _entries(names.FIN_COMMAND if controller.fins else names.COMMAND, [None] * 3, [None] * 3),
    }
    pla = {
        "state": _entries([names.variable(L.state.names[j]) for j in plant.state], [x0[j] for j in plant.state],
                          plant.state),
        "demand": _entries(names.FIN_COMMAND if controller.fins else
                           [names.variable(f"tau_{a}_demand") for a in "uqr"], [None] * 3, [None] * 3),
        "environment": _entries([names.variable(L.exo.names[j]) for j in plant.inputs], [None] * len(plant.inputs),
                                plant.inputs),
        "parameters": _entries(names.parameters(sc, [L.param.names[j] for j in plant.parameters]),
                               [p0[j] for j in plant.parameters], plant.parameters),
    }
    hold_every = sc.integrator.hold_every
    navigation = None
    if sc.navigation.enabled:
        settings = run_inputs.loop_settings(sc)
        nav = run_inputs.navigation_inputs(sc, settings)
        F = nav.layouts["filter"]
        navigation = {"filter": sc.navigation.filter, "every": int(settings[L.loop.index("navigation_every")]),
                      "size": len(F), "raw_start": F.slice("raw").start, "force_sum": F.index("force_sum"),
                      "parameters": _entries(names.navigation_parameters(sc, nav.layouts["param"].names),
                                             nav.parameters, [None] * len(nav.parameters))}
        controller.functions["navigation"] = split.build_navigation_side(L.family, f"{prefix}_controller")
    info = {
        "scenario": sc.name, "variant": sc.variant, "family": L.family, "prefix": prefix, "fins": controller.fins,
        "auvsim_version": _version(), "casadi_version": ca.__version__,
        "h": sc.integrator.h, "t_start": sc.integrator.t_start, "steps": sc.integrator.steps,
        "sample_every": hold_every, "measuring": bool(sc.sensors.enabled),
        "controller": ctl, "plant": pla, "navigation": navigation,
    }
    return info, controller, plant


def _version():
    from ..core.simulation import _version as version  # noqa: PLC0415

    return version()


def _define_block(P, kind, title, entries, with_default):
    lines = [f"/* {title}: index, name [unit] (default): description */"]
    seen = set()
    for i, e in enumerate(entries):
        macro = f"{P}_{kind}_{re.sub(r'[^A-Za-z0-9]', '_', e['name']).upper()}"
        if macro in seen:
            raise ExportError(f"two entries of the {title.lower()} give the C name {macro}")
        seen.add(macro)
        default = f" ({e['default']!r})" if with_default and "default" in e else ""
        lines.append(f"#define {macro} {i} /* {e['name']} [{e['unit']}]{default}: {_comment(e['description'])} */")
    return "\n".join(lines)


def _comment(text):
    return text.replace("*/", "* /")


def _template(name):
    return Template(resources.files("auvsim.export").joinpath("templates", name).read_text())


def _work_sizes(functions):
    sizes = [max(int(getattr(f, k)()) for f in functions) for k in ("sz_arg", "sz_res", "sz_iw", "sz_w")]
    return {k: max(1, v) for k, v in zip(("sz_arg", "sz_res", "sz_iw", "sz_w"), sizes)}


def sources(info, controller, plant, trajectory=None):
    """The files of an export (relative path -> bytes), from :func:`describe`'s results; with ``trajectory``
    (the scenario's reference) also its generator (:mod:`auvsim.export.reference`)."""
    from . import reference  # noqa: PLC0415 (only where a reference is exported)

    p = info["prefix"]
    P = p.upper()
    common = {"p": p, "P": P, "scenario": info["scenario"], "variant": info["variant"],
              "auvsim_version": info["auvsim_version"], "casadi_version": info["casadi_version"]}
    out = reference.sources(trajectory, info) if trajectory is not None else {}
    info["reference"] = trajectory is not None
    reference_lib = f"lib{p}_reference.a" if trajectory is not None else ""
    common.update(reference_lib=reference_lib, reference_rule=(
        f"\n{reference_lib}: $(OBJ)/{p}_reference.o\n\t$(AR) rcs $@ $^\n" if reference_lib else ""))
    ctl, pla = info["controller"], info["plant"]
    for side, functions in (("controller", controller.functions), ("plant", plant.functions)):
        base = f"{p}_{side}_kernels"
        c, h = c_source.generate(base, list(functions.values()))
        out[f"src/{base}.c"] = quiet_unused(c.decode()).encode()
        out[f"src/{base}.h"] = h
    tables = "\n\n".join([
        _define_block(P, "CONTROLLER_XC", "Controller states xc", ctl["state"], True),
        _define_block(P, "CONTROLLER_Y", "Measured plant state y", ctl["measurement"], False),
        _define_block(P, "CONTROLLER_JET", "The reference's jet (position and its first three derivatives)",
                      ctl["jet"], False),
        _define_block(P, "CONTROLLER_P", "Parameters p", ctl["parameters"], True),
        _define_block(P, "CONTROLLER_TAU", "Command tau (within its limits)", ctl["command"], False)])
    values = dict(common, GUARD=f"{P}_CONTROLLER_H", nx=len(ctl["state"]), ny=len(ctl["measurement"]),
                  **_navigation_values(info, common), **_water_values(info, common),
                  njet=len(ctl["jet"]), np=len(ctl["parameters"]), h=c_source.c_literal(info["h"]),
                  sample_every=max(1, info["sample_every"]), tables=tables, fins=int(info["fins"]),
                  default_p=", ".join(c_source.c_literal(e["default"]) for e in ctl["parameters"]),
                  default_xc=", ".join(c_source.c_literal(e["default"]) for e in ctl["state"]) or "0.0",
                  **_work_sizes(controller.functions.values()))
    out[f"include/{p}_controller.h"] = _template("controller.h.in").substitute(values).encode()
    out[f"src/{p}_controller.c"] = _template("controller.c.in").substitute(values).encode()
    tables = "\n\n".join([
        _define_block(P, "PLANT_XP", "Plant states xp", pla["state"], True),
        _define_block(P, "PLANT_U", "Force demanded u (the controller's command; the plant limits it)",
                      pla["demand"], False),
        _define_block(P, "PLANT_W", "Environment w", pla["environment"], False),
        _define_block(P, "PLANT_P", "Parameters p", pla["parameters"], True)])
    values = dict(common, GUARD=f"{P}_PLANT_H", nx=len(pla["state"]), nw=max(1, len(pla["environment"])),
                  np=len(pla["parameters"]), tables=tables,
                  default_p=", ".join(c_source.c_literal(e["default"]) for e in pla["parameters"]),
                  default_xp=", ".join(c_source.c_literal(e["default"]) for e in pla["state"]),
                  **_work_sizes(plant.functions.values()))
    out[f"include/{p}_plant.h"] = _template("plant.h.in").substitute(values).encode()
    out[f"src/{p}_plant.c"] = _template("plant.c.in").substitute(values).encode()
    out["Makefile"] = _template("Makefile.in").substitute(common).encode()
    out["README.md"] = _template("README.md.in").substitute(
        common, nx=len(ctl["state"]), np=len(ctl["parameters"]), h=info["h"],
        sample_every=max(1, info["sample_every"]), measuring="the sensors' samples" if info["measuring"]
        else "the true state (the scenario has no [sensors])").encode()
    out[DESCRIPTION] = (json.dumps(info, indent=1) + "\n").encode()
    return out


def _water_values(info, common):
    """The controller templates' pieces of the fin allocation's current (empty for a law on forces)."""
    if not info["fins"]:
        return dict(water_api="", water_code="", command_kind="the forces X [N], M [N m], N [N m] within tau_max")
    p = common["p"]
    return dict(
        command_kind="the propeller speed [rpm], the stern-plane and rudder angles [rad] within their limits",
        water_api=(f"\n/* The water current [m/s] (north, east, down) the fin allocation assumes (zero after init): the "
                   f"allocation\n * inverts the fins' lift at the velocity of y relative to it. */\nvoid "
                   f"{p}_controller_set_water({p}_controller *c, const double water[3]);\n"),
        water_code=(f"\nvoid {p}_controller_set_water({p}_controller *c, const double water[3]) {{\n"
                    "    memcpy(c->water, water, sizeof c->water);\n}\n"))


def _navigation_values(info, common):
    """The controller templates' navigation pieces (empty without the filter)."""
    nav = info["navigation"]
    if nav is None:
        return dict(navigation=0, navigation_sizes="", navigation_fields="", navigation_api="", navigation_defaults="",
                    navigation_init="", navigation_force="", navigation_code="")
    P = common["P"]
    values = dict(common, nnav=nav["size"], nnp=len(nav["parameters"]), nav_every=nav["every"],
                  raw_start=nav["raw_start"], family=info["family"],
                  nav_tables=_define_block(P, "CONTROLLER_NP", "Navigation filter settings np", nav["parameters"],
                                           True))
    force = nav["force_sum"]
    return dict(
        navigation=1,
        navigation_sizes=(f"\n#define {P}_CONTROLLER_NNAV {nav['size']}  /* the filter's vector (mean, covariance, "
                          f"samples, record) */\n#define {P}_CONTROLLER_NNP {len(nav['parameters'])}  /* the filter's "
                          f"settings */\n#define {P}_CONTROLLER_NAVIGATION_EVERY {nav['every']}  /* steps between "
                          "filter instants (the default of init) */"),
        navigation_fields=(f"\n    double nav[{P}_CONTROLLER_NNAV], nav_next[{P}_CONTROLLER_NNAV];"
                           f"\n    double np[{P}_CONTROLLER_NNP];"
                           f"\n    double estimate[{P}_CONTROLLER_NY]; /* the filter's estimate of the plant state */"
                           "\n    long nav_every, nav_steps;"),
        navigation_api=_template("navigation.h.in").substitute(values),
        navigation_defaults=(f"\nstatic const double DEFAULT_NP[{P}_CONTROLLER_NNP] = "
                             f"{{{', '.join(c_source.c_literal(e['default']) for e in nav['parameters'])}}};"),
        navigation_init=f"\n    {common['p']}_controller_init_navigation(c, NULL, {nav['every']});",
        # the surge force of the step, for the model-aided prediction to the next instant (the loop adds the
        # applied force; with ideal actuators it is this command)
        navigation_force=f"\n    c->nav[{force}] += c->tau[0];\n    c->nav[{force + 1}] += 1.0;",
        navigation_code=_template("navigation.c.in").substitute(values))


def write_library(sc, out, prefix="auvsim", reference=False):
    """Export scenario ``sc``'s controller and plant into the folder ``out`` (see the module's docstring),
    with ``reference`` also the generator of its reference; return the paths written. The folder is written
    whole or not at all (built beside it, then renamed)."""
    check_prefix(prefix)
    if ca.__version__ != codegen.CASADI_VERSION:
        raise ExportError(f"the export is verified with casadi {codegen.CASADI_VERSION}; this is casadi "
                          f"{ca.__version__}")
    out = check_output(out)
    info, controller, plant = describe(sc, prefix)
    content = sources(info, controller, plant, sc.trajectory if reference else None)
    staging = Path(tempfile.mkdtemp(prefix=f".{out.name}.", dir=out.parent if str(out.parent) else "."))
    try:
        for rel, data in content.items():
            target = staging / rel
            target.parent.mkdir(parents=True, exist_ok=True)
            target.write_bytes(data)
        os.chmod(staging, 0o755)
        if out.exists():
            shutil.rmtree(out)
        os.replace(staging, out)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    return [out / rel for rel in content]

