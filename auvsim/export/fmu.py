"""``auvsim export --fmu``: FMI 2.0 and FMI 3.0 Co-Simulation FMUs of a scenario's controller and plant, built
from the exported C library (:mod:`auvsim.export.library`; docs/export.md §6).

Each FMU holds ``modelDescription.xml``, its C sources (the library's and the FMI wrapper's) and the shared
library compiled for this platform (``binaries/linux64``, FMI 3.0's ``binaries/x86_64-linux``); the two
versions share the model's code (``templates/fmu_<side>.inc.in``) and differ in the FMI layer.  The controller FMU takes the measured plant state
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

from derivation import c_source

from .. import files
from . import library
from .errors import ExportError

#: The FMI platform folder of the shared library built here, by FMI version.
_PLATFORMS = {("Linux", "x86_64"): {2: "linux64", 3: "x86_64-linux"}}
#: The FMI versions written: 2.0 (what every importing tool reads) and 3.0.
VERSIONS = (2, 3)
_FLAGS = ["-O2", "-std=c99", "-ffp-contract=off", "-fno-builtin-fmax", "-fno-builtin-fmin", "-fPIC", "-shared", "-fvisibility=hidden", "-Wall", "-Wextra",
          "-Werror", "-pedantic"]


def _platform(version=2):
    key = (platform.system(), platform.machine())
    if key not in _PLATFORMS:
        raise ExportError(f"--fmu: FMUs are built for Linux on x86-64 here; this is {key[0]} {key[1]}")
    return _PLATFORMS[key][version]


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
    if info["fins"]:  # the current the fin allocation assumes
        offsets["WATER_START"] = _inputs(v, [{"name": f"water_{a}", "unit": "m/s", "description":
                                              f"the current the fin allocation assumes, {w} (earth frame)"}
                                             for a, w in (("n", "north"), ("e", "east"), ("d", "down"))])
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


def _model_description(info, side, identifier, guid, v, outputs, version=2):
    """``modelDescription.xml`` of FMI 2.0 (``ScalarVariable``; value references per type) or 3.0 (typed
    variables; value references unique: the Int32 ones after the reals; the independent variable ``time``)."""
    units = sorted({r["unit"] for r in v.reals if r["unit"]})
    description = f"the {side} of auvsim scenario {info['scenario']} (variant {info['variant']})"
    token = "guid" if version == 2 else "instantiationToken"
    lines = ['<?xml version="1.0" encoding="UTF-8"?>',
             f'<fmiModelDescription fmiVersion="{version}.0" modelName={quoteattr(identifier)} {token}="{guid}"',
             f"  description={quoteattr(description)}",
             f"  generationTool=\"auvsim {info['auvsim_version']}\" variableNamingConvention=\"flat\""
             + (' numberOfEventIndicators="0">' if version == 2 else ">"),
             f'  <CoSimulation modelIdentifier="{identifier}" canHandleVariableCommunicationStepSize="true"'
             + (' canGetAndSetFMUstate="true" canSerializeFMUstate="true"/>' if version == 2 else
                ' canGetAndSetFMUState="true" canSerializeFMUState="true"/>'),
             "  <UnitDefinitions>"]
    lines += [f"    <Unit name={quoteattr(u)}/>" for u in units]
    lines += ["  </UnitDefinitions>", "  <ModelVariables>"]
    for vr, r in enumerate(v.reals):
        initial = ' initial="calculated"' if r["causality"] in ("output", "local") else ""
        start = "" if initial else f' start="{_xml_double(r["start"])}"'
        unit = f" unit={quoteattr(r['unit'])}" if r["unit"] else ""
        head = (f'name={quoteattr(r["name"])} valueReference="{vr}" description={quoteattr(r["description"])} '
                f'causality="{r["causality"]}" variability="{r["variability"]}"{initial}')
        lines.append(f"    <ScalarVariable {head}><Real{unit}{start}/></ScalarVariable>" if version == 2 else
                     f"    <Float64 {head}{unit}{start}/>")
    if version == 3:
        lines.append(f'    <Float64 name="time" valueReference="{len(v.reals)}" causality="independent" '
                     'variability="continuous" description="simulated time" unit="s"/>')
    for k, r in enumerate(v.integers):
        vr = k if version == 2 else len(v.reals) + 1 + k
        head = (f'name={quoteattr(r["name"])} valueReference="{vr}" description={quoteattr(r["description"])} '
                'causality="parameter" variability="fixed"')
        lines.append(f'    <ScalarVariable {head}><Integer start="{int(r["start"])}"/></ScalarVariable>'
                     if version == 2 else f'    <Int32 {head} start="{int(r["start"])}"/>')
    lines += ["  </ModelVariables>", "  <ModelStructure>"]
    if version == 2:
        lines += ["    <Outputs>"] + [f'      <Unknown index="{vr + 1}"/>' for vr in outputs] + ["    </Outputs>"]
        lines += ["    <InitialUnknowns>"] + [f'      <Unknown index="{vr + 1}"/>' for vr in outputs]
        lines += ["    </InitialUnknowns>"]
    else:
        lines += [f'    <Output valueReference="{vr}"/>' for vr in outputs]
        lines += [f'    <InitialUnknown valueReference="{vr}"/>' for vr in outputs]
    lines += ["  </ModelStructure>", "</fmiModelDescription>", ""]
    if "s" not in units and version == 3:  # the time's unit
        lines.insert(lines.index("  </UnitDefinitions>"), '    <Unit name="s"/>')
    return "\n".join(lines)


def _wrapper(info, side, guid, v, offsets, version=2):
    p = info["prefix"]
    common = {"p": p, "P": p.upper(), "scenario": info["scenario"], "variant": info["variant"]}
    model = library._template(f"fmu_{side}.inc.in").substitute(common)
    if version == 3:  # the independent variable after the reals
        offsets = dict(offsets, TIME_VR=len(v.reals))
    n_real = len(v.reals) + (version == 3)
    reals = v.reals + ([dict(kind=2, start=0.0)] if version == 3 else [])
    return library._template(f"fmu{version}.c.in").substitute(
        common, side=side, guid=guid, model_code=model, n_real=n_real, n_integer=max(1, len(v.integers)),
        offsets="\n".join(f"#define {k} {n}" for k, n in offsets.items()),
        real_kind=", ".join(str(r["kind"]) for r in reals),
        real_start=", ".join(c_source.c_literal(float(r["start"])) for r in reals),
        integer_start=", ".join(str(int(r["start"])) for r in v.integers) or "0")


def build_fmu(info, sources, side, out_path, version=2):
    """Write the FMI ``version`` (2 or 3) FMU of ``side`` ("controller" or "plant") to ``out_path``; ``sources``:
    :func:`library.sources`."""
    p = info["prefix"]
    identifier = f"{p}_{side}"
    v, offsets, outputs = (_controller_variables if side == "controller" else _plant_variables)(info)
    digest = hashlib.sha256(b"".join(sources[k] for k in sorted(sources) if side in k))
    digest.update(repr((version, v.reals)).encode())
    guid = "{" + "-".join((digest.hexdigest()[:8], digest.hexdigest()[8:12], digest.hexdigest()[12:16],
                           digest.hexdigest()[16:20], digest.hexdigest()[20:32])) + "}"
    members = {f"sources/{Path(k).name}": data for k, data in sources.items()
               if k.startswith(("src/", "include/")) and Path(k).name.startswith(identifier)}
    members[f"sources/auvsim_fmi{version}.h"] = library._template(f"auvsim_fmi{version}.h").template.encode()
    members[f"sources/{identifier}_fmu.c"] = _wrapper(info, side, guid, v, offsets, version).encode()
    members["modelDescription.xml"] = _model_description(info, side, identifier, guid, v, outputs, version).encode()
    with tempfile.TemporaryDirectory() as tmp:
        for name, data in members.items():
            (Path(tmp) / name).parent.mkdir(parents=True, exist_ok=True)
            (Path(tmp) / name).write_bytes(data)
        binary = Path(tmp) / "binaries" / _platform(version) / f"{identifier}.so"
        binary.parent.mkdir(parents=True)
        c_files = sorted(str(Path(tmp) / n) for n in members if n.endswith(".c"))
        build = subprocess.run([_compiler(), *_FLAGS, "-I", str(Path(tmp) / "sources"), *c_files, "-lm", "-o",
                                str(binary)], capture_output=True, text=True)
        if build.returncode != 0:
            raise ExportError(f"--fmu: the {side} FMU's library did not compile:\n{build.stderr.strip()[-2000:]}")
        members[f"binaries/{_platform(version)}/{identifier}.so"] = binary.read_bytes()
    with files.atomic_path(out_path) as tmp_zip:
        with zipfile.ZipFile(tmp_zip, "w", zipfile.ZIP_DEFLATED) as zf:
            for name in sorted(members):
                info_entry = zipfile.ZipInfo(name, date_time=(2026, 1, 1, 0, 0, 0))
                info_entry.external_attr = 0o644 << 16
                zf.writestr(info_entry, members[name], zipfile.ZIP_DEFLATED)
    return Path(out_path)


def write_fmus(sc, out, prefix="auvsim"):
    """Export scenario ``sc``'s controller and plant as FMI 2.0 and 3.0 Co-Simulation FMUs into folder ``out``
    (``<prefix>_controller.fmu`` and ``<prefix>_plant.fmu`` of FMI 2.0, ``fmi3/`` the same of FMI 3.0); return
    their paths, FMI 2.0's first."""
    library.check_prefix(prefix)
    out = library.check_output(out)
    _platform()
    _compiler()
    if sc.navigation.enabled:
        raise ExportError(f"--fmu: scenario {sc.name!r} has [navigation] on; the FMUs do not carry the navigation "
                          "filter (docs/export.md §8): export the library (without --fmu), which does")
    info, controller, plant = library.describe(sc, prefix)
    sources = library.sources(info, controller, plant)
    (out / "fmi3").mkdir(parents=True, exist_ok=True)
    written = [build_fmu(info, sources, side, (out if version == 2 else out / "fmi3") / f"{prefix}_{side}.fmu",
                         version) for version in VERSIONS for side in ("controller", "plant")]
    files.write_text_atomic(out / library.DESCRIPTION, sources[library.DESCRIPTION].decode())
    return written
