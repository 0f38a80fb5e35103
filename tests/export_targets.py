"""What an exported controller (auvsim export) costs on embedded targets, measured with Debian's cross toolchains
(tests/test_export_targets.py; the numbers in docs/export.md §4):

* :func:`cortex_m_footprint`: flash and RAM on a Cortex-M4F (single-precision FPU: doubles in software) and a
  Cortex-M7 (double-precision FPU), from the smallest firmware that steps a controller
  (tests/c/export_firmware.c) less the same firmware without it, with the C library's math (newlib) linked in;
  and the deepest stack of the controller's own functions (GCC's -fstack-usage);
* :func:`aarch64_instructions`: the instructions of one controller step on aarch64, counted under qemu-user
  (one trace line per instruction with -singlestep; the difference of two runs with different step counts).
"""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

C_DIR = Path(__file__).resolve().parent / "c"
STRICT = ["-std=c99", "-ffp-contract=off", "-fno-builtin-fmax", "-fno-builtin-fmin", "-Wall", "-Wextra", "-Werror", "-pedantic"]
ARM_GCC, AARCH64_GCC, QEMU = "arm-none-eabi-gcc", "aarch64-linux-gnu-gcc", "qemu-aarch64"
CORES = {
    "Cortex-M4F": ["-mcpu=cortex-m4", "-mfpu=fpv4-sp-d16", "-mfloat-abi=hard", "-mthumb"],
    "Cortex-M7": ["-mcpu=cortex-m7", "-mfpu=fpv5-d16", "-mfloat-abi=hard", "-mthumb"],
}


def missing(*tools):
    """The tools of ``tools`` not on PATH (a test skips, naming them)."""
    return [t for t in tools if shutil.which(t) is None]


def compiler_version(compiler):
    return subprocess.run([compiler, "-dumpfullversion"], capture_output=True, text=True, check=True).stdout.strip()


def _sources(folder):
    return sorted(str(p) for p in (Path(folder) / "src").glob("*_controller*.c"))


def _run(command, **kwargs):
    done = subprocess.run(command, capture_output=True, text=True, timeout=900, **kwargs)
    if done.returncode != 0:
        raise AssertionError(f"{' '.join(command[:3])} ... failed:\n{done.stdout[-2000:]}{done.stderr[-3000:]}")
    return done


def _size(elf):
    out = _run(["arm-none-eabi-size", "-A", str(elf)]).stdout
    sections = {m.group(1): int(m.group(2)) for m in re.finditer(r"^(\.\S+)\s+(\d+)", out, re.M)}
    flash = sum(sections.get(s, 0) for s in (".isr_vector", ".text", ".rodata", ".ARM.exidx", ".ARM.extab",
                                              ".init_array", ".fini_array", ".data"))
    ram = sections.get(".data", 0) + sections.get(".bss", 0)
    return flash, ram


def cortex_m_footprint(folder, core, work):
    """``{"flash", "ram", "stack"}`` in bytes of the exported controller in ``folder`` on ``core`` (a key of
    :data:`CORES`), built with -O2 and the strict flags in ``work``."""
    work = Path(work)
    work.mkdir(parents=True, exist_ok=True)
    flags = ["-O2", *STRICT, *CORES[core], "-ffunction-sections", "-fdata-sections"]
    objects = []
    for source in _sources(folder):
        obj = work / (Path(source).stem + ".o")
        _run([ARM_GCC, *flags, "-fstack-usage", "-I", str(Path(folder) / "include"), "-I", str(Path(folder) / "src"),
              "-c", source, "-o", str(obj)])
        objects.append(str(obj))
    sizes = {}
    for variant, extra in (("with", []), ("without", ["-DBASELINE"])):
        elf = work / f"firmware_{variant}.elf"
        _run([ARM_GCC, *flags, *extra, "-I", str(Path(folder) / "include"), str(C_DIR / "export_firmware.c"),
              *objects, "-lm", "-Wl,--gc-sections", "--specs=nano.specs", "--specs=nosys.specs", "-o", str(elf)])
        sizes[variant] = _size(elf)
    stack = 0
    for su in work.glob("*.su"):
        for line in su.read_text().splitlines():
            stack = max(stack, int(line.split("\t")[1]))
    return {"flash": sizes["with"][0] - sizes["without"][0], "ram": sizes["with"][1] - sizes["without"][1],
            "stack": stack}


def build_aarch64(folder, main_source, out, extra_sources=()):
    """A static aarch64 binary of ``main_source`` with the exported library of ``folder``."""
    sources = sorted(str(p) for p in (Path(folder) / "src").glob("*.c"))
    _run([AARCH64_GCC, "-O2", *STRICT[:2], "-static", "-I", str(Path(folder) / "include"), "-I",
          str(Path(folder) / "src"), str(main_source), *extra_sources, *sources, "-lm", "-o", str(out)])
    return out


def _trace_lines(binary, steps, log):
    _run([QEMU, "-singlestep", "-d", "nochain,exec", "-D", str(log), str(binary), str(steps)])
    with open(log, "rb") as f:
        return sum(chunk.count(b"Trace") for chunk in iter(lambda: f.read(1 << 20), b""))


def aarch64_instructions(folder, work, steps=(50, 150)):
    """Instructions of one ``<prefix>_controller_step`` on aarch64 (see the module's docstring)."""
    work = Path(work)
    work.mkdir(parents=True, exist_ok=True)
    binary = build_aarch64(folder, C_DIR / "export_step_count.c", work / "step_count")
    counts = [_trace_lines(binary, n, work / f"trace_{n}.log") for n in steps]
    for n in steps:
        (work / f"trace_{n}.log").unlink()
    return (counts[1] - counts[0]) / (steps[1] - steps[0])
