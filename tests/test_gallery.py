"""The gallery of examples (``examples/gallery/plot_*.py``, sphinx-gallery scripts), each run as a script.

Every example asserts what it shows, so a change of the API or of a result that an example relies
on fails here. Each runs in a subprocess of its own, from a temporary folder (not the repository's
root, whose source folder has no compiled extension), with matplotlib's non-interactive backend, so
that ``plt.show()`` returns at once. The examples are found by their names: a new one is tested
without a change here.
"""

import os
import subprocess
import sys
from pathlib import Path

import pytest

GALLERY = Path(__file__).resolve().parent.parent / "examples" / "gallery"
EXAMPLES = sorted(GALLERY.glob("plot_*.py"))
#: Seconds an example may take (each runs in a few seconds on two cores).
TIMEOUT_S = 300


def test_the_gallery_has_its_examples_and_its_header():
    assert len(EXAMPLES) >= 8, [p.name for p in EXAMPLES]
    assert (GALLERY / "GALLERY_HEADER.rst").read_text().startswith("Gallery\n=======\n")


@pytest.mark.parametrize("script", EXAMPLES, ids=lambda p: p.stem)
def test_the_example_runs(script, tmp_path):
    env = dict(os.environ, MPLBACKEND="Agg")
    done = subprocess.run([sys.executable, str(script)], cwd=tmp_path, env=env, capture_output=True, text=True,
                          timeout=TIMEOUT_S)
    assert done.returncode == 0, f"{script.name} failed:\n{done.stderr[-6000:]}"
    assert not any(tmp_path.iterdir()), f"{script.name} wrote into its working folder: {list(tmp_path.iterdir())}"


@pytest.mark.parametrize("script", EXAMPLES, ids=lambda p: p.stem)
def test_the_example_is_a_sphinx_gallery_script(script):
    """A docstring first, whose first line is the title underlined with '=', then cells of '# %%'."""
    text = script.read_text()
    assert text.startswith('"""\n'), f"{script.name}: the docstring must come first"
    title, underline = text.splitlines()[1:3]
    assert title and set(underline) == {"="} and len(underline) == len(title), (title, underline)
    assert text.count("\n# %%\n") >= 2
    assert "savefig" not in text
