"""generated/ is fresh, deterministic, prefixed, and matches what is installed."""

import hashlib
import json
import re
from pathlib import Path

import casadi
import pytest

from auvsim import manifest
from auvsim.commands import cli
from derivation import codegen, layout

REPO = Path(__file__).resolve().parent.parent
GENERATED = REPO / "generated"


def test_generated_code_is_fresh(tmp_path, capsys):
    """``auvsim generate`` (the command README gives; derivation.codegen.generate) writes generated/ as it is,
    byte for byte: one derivation checks both the command and the freshness (issue 26: they were two)."""
    assert cli.main(["generate", "--out", str(tmp_path)]) == 0
    names = sorted(Path(line).name for line in capsys.readouterr().out.splitlines())
    assert names == sorted(p.name for p in GENERATED.iterdir() if p.is_file())
    for name in names:
        assert (tmp_path / name).read_bytes() == (GENERATED / name).read_bytes(), (
            f"generated/{name} is stale: run `auvsim generate` (or python -m derivation.codegen)")


def test_manifest_describes_the_source():
    data = json.loads((GENERATED / "manifest.json").read_text())
    source = (GENERATED / data["source"]).read_bytes()
    assert hashlib.sha256(source).hexdigest() == data["source_sha256"]
    assert data["casadi_version"] == codegen.CASADI_VERSION == casadi.__version__
    assert f"CasADi {codegen.CASADI_VERSION}" in source.decode()[:200]
    for family, entry in data["families"].items():
        assert hashlib.sha256((GENERATED / entry["source"]).read_bytes()).hexdigest() == entry["source_sha256"]
        assert entry["source"] == codegen.FAMILY_SOURCES[family] + ".c"
    # the paper family's entry is the top level of the manifest, as before there were families
    assert data["families"]["paper"]["layouts"] == data["layouts"]
    assert data["families"]["paper"]["source_sha256"] == data["source_sha256"]
    assert data == manifest.load(), "the installed manifest differs from generated/: reinstall"


def test_the_paper_familys_c_is_unchanged():
    """The existing variants' generated C stays byte for byte what it was before the REMUS 100 family
    (tests/reference/paper_family_c.json: a reviewed hash; change it only with a reviewed change of
    the paper's variants)."""
    reference = json.loads((REPO / "tests" / "reference" / "paper_family_c.json").read_text())
    for name, digest in reference["sha256"].items():
        assert hashlib.sha256((GENERATED / name).read_bytes()).hexdigest() == digest, name


@pytest.mark.parametrize("family", sorted(codegen.FAMILY_SOURCES))
def test_every_exported_symbol_is_prefixed(family):
    header = (GENERATED / f"{codegen.FAMILY_SOURCES[family]}.h").read_text()
    functions = [re.search(r"([A-Za-z_][A-Za-z0-9_]*)\s*\(", line).group(1)
                 for line in header.splitlines()
                 if line.rstrip().endswith(");") and not line.lstrip().startswith(("#", "typedef", "/*"))]
    assert functions, "no function declarations found"
    assert all(f.startswith(layout.PROJECT_PREFIX + "_") for f in functions), functions
    names = [n for n in layout.GENERATED_VARIANTS if manifest.family_of(n) == family]
    assert names and all(f"auvsim_{n}_step" in functions for n in names)
    assert f'#include "{codegen.FAMILY_SOURCES[family]}.h"' in (GENERATED / codegen.FAMILIES_HEADER).read_text()


def test_layout_sizes_in_manifest():
    data = manifest.load()
    for name, variant in data["variants"].items():
        vectors = layout.FAMILY_LAYOUTS[variant["family"]]
        assert variant["family"] == variant["options"]["plant"]
        step = variant["functions"]["step"]
        assert [n for n, _ in step["inputs"]] == ["x", "exo0", "exo_half", "exo1", "p", "hold", "h"]
        sizes = dict(step["inputs"])
        assert (sizes["x"], sizes["exo0"], sizes["p"], sizes["hold"]) == tuple(
            len(vectors[v]) for v in ("state", "exo", "param", "hold")), name
        assert dict(step["outputs"])["aux"] == len(vectors["step_aux"])
        assert dict(variant["functions"]["outputs"]["outputs"])["y"] == len(vectors["output"])
        assert dict(variant["functions"]["control"]["outputs"])["y"] == len(vectors["control"])
        assert manifest.variant_layouts(name).state.names == vectors["state"].names
