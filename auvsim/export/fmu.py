"""``auvsim export --fmu``: FMI 2.0 Co-Simulation FMUs of a scenario's controller and plant, built from the
exported C library (:mod:`auvsim.export.library`; docs/export.md §5).

Each FMU holds ``modelDescription.xml``, its C sources (the library's and the FMI wrapper's) and the shared
library compiled for this platform (``binaries/linux64``).  The controller FMU takes the measured plant state
and the reference's jet at each communication point as inputs and gives the held command; within a step it
extrapolates the jet from its own derivatives (an FMU sees its inputs at communication points only).  The
plant FMU takes the demanded force and the environment, held over a step, and gives its state.
"""

from __future__ import annotations

import hashlib
import os
import platform
import shutil
import subprocess
import tempfile
import zipfile
from pathlib import Path
from xml.sax.saxutils import quoteattr

from .. import files
from . import library
from .library import ExportError

#: The FMI platform folder of the shared library built here.
_PLATFORMS = {("Linux", "x86_64"): "linux64"}
_FLAGS = ["-O2", "-std=c99", "-ffp-contract=off", "-fPIC", "-shared", "-fvisibility=hidden", "-Wall", "-Wextra",
          "-Werror", "-pedantic"]


def _platform():
    key = (platform.system(), platform.machine())
    if key not in _PLATFORMS:
        raise ExportError(f"--fmu: FMUs are built for Linux here; this is {key[0]} {key[1]}")
    return _PLATFORMS[key]


def _compiler():
    for name in (os.environ.get("CC"), "cc", "gcc", "clang"):
        if name and shutil.which(name):
            return shutil.which(name)
    raise ExportError("--fmu: no C compiler found (set CC, or install gcc): an FMU carries a compiled library")


class _Variables:
    """The model variables of one FMU, in value-reference order (reals, then integers)."""

    def __init__(self):
        self.reals, self.integers = [], []

    def real(self, name, causality, variability, start, unit, description, kind):
        self.reals.append(dict(name=name, causality=causality, variability=variability, start=start, unit=unit,
                               description=description, kind=kind))
        return len(self.reals) - 1

    def block(self, prefix, entries, causality, variability, kind, starts=None):
        first = len(self.reals)
        for k, e in enumerate(entries):
            start = starts[k] if starts is not None else e.get("default", 0.0)
            self.real(f"{prefix}{e['name']}", causality, variability, start, e["unit"], e["description"], kind)
        return first


def _fixed(info, side, initial_start):
    """A side's variables up to its inputs: its parameters, its initial state (``initial_<state>``) and its step."""
    entries = info[side]
    v = _Variables()
    offsets = {"P_START": v.block("", entries["parameters"], "parameter", "fixed", 0)}
    offsets[initial_start] = v.block("initial_", entries["state"], "parameter", "fixed", 0)
    offsets["STEP_VR"] = v.real("step", "parameter", "fixed", info["h"], "s", f"the {side}'s integration step", 0)
    return v, offsets


def _inputs(v, entries):
    return v.block("", entries, "input", "continuous", 1, starts=[0.0] * len(entries))


def _controller_variables(info):
    ctl = info["controller"]
    v, offsets = _fixed(info, "controller", "XC0_START")
    offsets["Y_START"] = _inputs(v, ctl["measurement"])
    offsets["JET_START"] = _inputs(v, ctl["jet"])
    offsets["TAU_START"] = v.block("", ctl["command"], "output", "discrete", 2, starts=[0.0] * 3)
    offsets["XC_START"] = v.block("", ctl["state"], "local", "continuous", 2)
    v.integers.append(dict(name="sample_every", start=max(1, info["sample_every"]),
                           description="steps between samples of the command"))
    return v, offsets, range(offsets["TAU_START"], offsets["TAU_START"] + 3)


def _plant_variables(info):
    pla = info["plant"]
    v, offsets = _fixed(info, "plant", "XP0_START")
    offsets["U_START"] = _inputs(v, pla["demand"])
    offsets["W_START"] = _inputs(v, pla["environment"])
    offsets["XP_START"] = v.block("", pla["state"], "output", "continuous", 2)
    return v, offsets, range(offsets["XP_START"], offsets["XP_START"] + len(pla["state"]))


def _xml_double(value):
    """A double as XML Schema writes it (INF, -INF, NaN; else the shortest round-trip)."""
    value = float(value)
    if value != value:
        return "NaN"
    if value in (float("inf"), float("-inf")):
        return "INF" if value > 0 else "-INF"
    return repr(value)


def _model_description(info, side, identifier, guid, v, outputs):
    units = sorted({r["unit"] for r in v.reals if r["unit"]})
    description = f"the {side} of auvsim scenario {info['scenario']} (variant {info['variant']})"
    lines = ['<?xml version="1.0" encoding="UTF-8"?>',
             f'<fmiModelDescription fmiVersion="2.0" modelName={quoteattr(identifier)} guid="{guid}"',
             f"  description={quoteattr(description)}",
             f"  generationTool=\"auvsim {info['auvsim_version']}\" variableNamingConvention=\"flat\""
             ' numberOfEventIndicators="0">',
             f'  <CoSimulation modelIdentifier="{identifier}" canHandleVariableCommunicationStepSize="true"'
             ' canGetAndSetFMUstate="true" canSerializeFMUstate="true"/>',
             "  <UnitDefinitions>"]
    lines += [f"    <Unit name={quoteattr(u)}/>" for u in units]
    lines += ["  </UnitDefinitions>", "  <ModelVariables>"]
    for vr, r in enumerate(v.reals):
        initial = ' initial="calculated"' if r["causality"] in ("output", "local") else ""
        start = "" if initial else f' start="{_xml_double(r["start"])}"'
        unit = f" unit={quoteattr(r['unit'])}" if r["unit"] else ""
        lines.append(f'    <ScalarVariable name={quoteattr(r["name"])} valueReference="{vr}" '
                     f'description={quoteattr(r["description"])} causality="{r["causality"]}" '
                     f'variability="{r["variability"]}"{initial}><Real{unit}{start}/></ScalarVariable>')
    for vr, r in enumerate(v.integers):
        lines.append(f'    <ScalarVariable name={quoteattr(r["name"])} valueReference="{vr}" '
                     f'description={quoteattr(r["description"])} causality="parameter" variability="fixed">'
                     f'<Integer start="{int(r["start"])}"/></ScalarVariable>')
    lines += ["  </ModelVariables>", "  <ModelStructure>", "    <Outputs>"]
    lines += [f'      <Unknown index="{vr + 1}"/>' for vr in outputs]
    lines += ["    </Outputs>", "    <InitialUnknowns>"]
    lines += [f'      <Unknown index="{vr + 1}"/>' for vr in outputs]
    lines += ["    </InitialUnknowns>", "  </ModelStructure>", "</fmiModelDescription>", ""]
    return "\n".join(lines)


def _wrapper(info, side, guid, v, offsets):
    p = info["prefix"]
    common = {"p": p, "P": p.upper(), "scenario": info["scenario"], "variant": info["variant"]}
    model = library._template(f"fmu2_{side}.inc.in").substitute(common)
    return library._template("fmu2.c.in").substitute(
        common, side=side, guid=guid, model_code=model, n_real=len(v.reals), n_integer=max(1, len(v.integers)),
        offsets="\n".join(f"#define {k} {n}" for k, n in offsets.items()),
        real_kind=", ".join(str(r["kind"]) for r in v.reals),
        real_start=", ".join(library._c_number(float(r["start"])) for r in v.reals),
        integer_start=", ".join(str(int(r["start"])) for r in v.integers) or "0")


def build_fmu(info, sources, side, out_path):
    """Write the FMU of ``side`` ("controller" or "plant") to ``out_path``; ``sources``: :func:`library.sources`."""
    p = info["prefix"]
    identifier = f"{p}_{side}"
    v, offsets, outputs = (_controller_variables if side == "controller" else _plant_variables)(info)
    digest = hashlib.sha256(b"".join(sources[k] for k in sorted(sources) if side in k))
    digest.update(repr(v.reals).encode())
    guid = "{" + "-".join((digest.hexdigest()[:8], digest.hexdigest()[8:12], digest.hexdigest()[12:16],
                           digest.hexdigest()[16:20], digest.hexdigest()[20:32])) + "}"
    members = {f"sources/{Path(k).name}": data for k, data in sources.items()
               if k.startswith(("src/", "include/")) and Path(k).name.startswith(identifier)}
    members["sources/auvsim_fmi2.h"] = library._template("auvsim_fmi2.h").template.encode()
    members[f"sources/{identifier}_fmu.c"] = _wrapper(info, side, guid, v, offsets).encode()
    members["modelDescription.xml"] = _model_description(info, side, identifier, guid, v, outputs).encode()
    with tempfile.TemporaryDirectory() as tmp:
        for name, data in members.items():
            (Path(tmp) / name).parent.mkdir(parents=True, exist_ok=True)
            (Path(tmp) / name).write_bytes(data)
        binary = Path(tmp) / "binaries" / _platform() / f"{identifier}.so"
        binary.parent.mkdir(parents=True)
        c_files = sorted(str(Path(tmp) / n) for n in members if n.endswith(".c"))
        build = subprocess.run([_compiler(), *_FLAGS, "-I", str(Path(tmp) / "sources"), *c_files, "-lm", "-o",
                                str(binary)], capture_output=True, text=True)
        if build.returncode != 0:
            raise ExportError(f"--fmu: the {side} FMU's library did not compile:\n{build.stderr.strip()[-2000:]}")
        members[f"binaries/{_platform()}/{identifier}.so"] = binary.read_bytes()
    with files.atomic_path(out_path) as tmp_zip:
        with zipfile.ZipFile(tmp_zip, "w", zipfile.ZIP_DEFLATED) as zf:
            for name in sorted(members):
                info_entry = zipfile.ZipInfo(name, date_time=(2026, 1, 1, 0, 0, 0))
                info_entry.external_attr = 0o644 << 16
                zf.writestr(info_entry, members[name], zipfile.ZIP_DEFLATED)
    return Path(out_path)


def write_fmus(sc, out, prefix="auvsim"):
    """Export scenario ``sc``'s controller and plant as FMI 2.0 Co-Simulation FMUs into folder ``out``
    (``<prefix>_controller.fmu``, ``<prefix>_plant.fmu``); return their paths."""
    library.check_prefix(prefix)
    out = library.check_output(out)
    _platform()
    _compiler()
    if sc.navigation.enabled:
        raise ExportError(f"--fmu: scenario {sc.name!r} has [navigation] on; the FMUs do not carry the navigation "
                          "filter (docs/export.md §7): export the library (without --fmu), which does")
    info, controller, plant = library.describe(sc, prefix)
    sources = library.sources(info, controller, plant)
    out.mkdir(parents=True, exist_ok=True)
    written = [build_fmu(info, sources, side, out / f"{prefix}_{side}.fmu") for side in ("controller", "plant")]
    files.write_text_atomic(out / library.DESCRIPTION, sources[library.DESCRIPTION].decode())
    return written
