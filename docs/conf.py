"""Sphinx configuration of auvsim's documentation site (issue 27).

Build: ``sphinx-build -W -b html docs docs/_build/html`` with the ``docs`` extra installed. Nothing is fetched
from the network: the theme, the search index and the gallery's figures are all built here.  The scenario,
campaign and objective references, the API pages and the results' variables are generated at build time from
the code (``docs/_ext/auvsim_docs.py``); the gallery runs ``examples/gallery/`` and embeds its figures.
"""

import importlib.metadata
import os
import shutil
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
# ``python -m sphinx`` from the repository's root puts the root on sys.path, and ``import auvsim`` would then
# import the source folder, which has no compiled extension: document the installed package instead.
sys.path[:] = [p for p in sys.path if Path(p or os.getcwd()).resolve() != ROOT]
sys.path.insert(0, str(HERE / "_ext"))


project = "auvsim"
author = "the auvsim authors"
copyright = "2026, the auvsim authors"
release = version = importlib.metadata.version("auvsim")

extensions = [
    "myst_parser",
    "numpydoc",
    "sphinx.ext.autodoc",
    "sphinx_copybutton",
    "sphinx_gallery.gen_gallery",
    "auvsim_docs",
]
root_doc = "index"
source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
exclude_patterns = ["_build", "README.md", "baselines", "tuning", "navigation", "**/__pycache__"]
templates_path = []
nitpicky = False

myst_heading_anchors = 3

numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
autodoc_member_order = "bysource"
autodoc_typehints = "none"

html_theme = "pydata_sphinx_theme"
html_title = "auvsim"
html_static_path = ["_static"]
html_css_files = ["auvsim.css"]
html_theme_options = {
    "navigation_with_keys": False,
    "show_toc_level": 2,
    "footer_start": ["copyright"],
    "footer_end": ["sphinx-version"],
}

# sphinx-gallery writes its pages into the sources (docs/gallery/, ignored by git): start from none, so that a
# removed or renamed example leaves no stale page behind (the examples run in seconds; nothing is cached).
shutil.rmtree(HERE / "gallery", ignore_errors=True)
sphinx_gallery_conf = {
    "examples_dirs": str(ROOT / "examples" / "gallery"),
    "gallery_dirs": "gallery",
    "filename_pattern": r"/plot_",
    "download_all_examples": False,
    "remove_config_comments": True,
    "within_subsection_order": "FileNameSortKey",
    "write_computation_times": False,  # it would write docs/sg_execution_times.rst into the sources
}
