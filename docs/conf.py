"""Sphinx configuration of etzd's documentation site.

Build: ``pip install ".[docs]"`` then ``sphinx-build -W -n -b html docs docs/_build/html``.  The site is
self-contained (no intersphinx, no remote images, fonts or scripts), so it builds and reads offline.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import etzd

ROOT = Path(__file__).resolve().parents[1]

project = "etzd"
author = "the etzd developers"
copyright = "the etzd developers"  # noqa: A001 - Sphinx's name
version = release = etzd.__version__

extensions = [
    "myst_parser",
    "numpydoc",
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx_gallery.gen_gallery",
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
root_doc = "index"
exclude_patterns = ["_build", "**/*.ipynb", "auto_examples/*.py", "auto_examples/*.zip"]
templates_path = ["_templates"]
nitpicky = True
# Names of other libraries: the offline build has no intersphinx inventories to link them to.
nitpick_ignore_regex = [(r"py:.*", r"(numpy|scipy|matplotlib|concurrent|os|dask|distributed|mujoco|pandas)(\..*)?")]

# -- MyST: ordinary Markdown pages (one H1, code fences, tables, relative links to other pages) -----------
myst_heading_anchors = 3
myst_enable_extensions = ["colon_fence", "deflist"]

# -- API reference -------------------------------------------------------------------------------------------
autosummary_generate = True
autosummary_imported_members = True
autodoc_typehints = "none"  # the docstrings state the types; signature hints would need intersphinx
numpydoc_show_class_members = False
numpydoc_xref_param_type = False
numpydoc_class_members_toctree = False
# Every public docstring documents its parameters (none unknown, in order) and what it returns or yields.
numpydoc_validation_checks = {"GL08", "PR01", "PR02", "PR03", "RT01", "YD01"}
# A registry instance's docstring is the Registry class's, which is validated on the class's own page.
numpydoc_validation_exclude = {r"^etzd\.(ACTUATORS|CONTROLLERS|ESTIMATORS|PLANTS|TRIGGERS)$", r"^etzd\.tasks\.TASKS$"}
# An override without a docstring of its own is documented once, on the class that defines it.
autodoc_inherit_docstrings = False

# -- Gallery: every example runs at build time; a failing one fails the build --------------------------------
sphinx_gallery_conf = {
    "examples_dirs": str(ROOT / "examples"),
    "gallery_dirs": "auto_examples",
    "filename_pattern": r".*\.py$",
    "ignore_pattern": r"(/_|__init__\.py)",
    "abort_on_example_error": True,
    "download_all_examples": False,
    "remove_config_comments": True,
    "within_subsection_order": "FileNameSortKey",
    "matplotlib_animations": False,
    "image_scrapers": ("_gallery.etzd_figures", "matplotlib"),
    "show_memory": False,
    # The computation-times pages load jQuery and DataTables from CDNs; the site stays offline-clean.
    "write_computation_times": False,
    "plot_gallery": "True",
}
os.environ.setdefault("MPLBACKEND", "Agg")

# -- HTML ----------------------------------------------------------------------------------------------------
html_theme = "pydata_sphinx_theme"
html_title = f"etzd {release}"
html_static_path: list[str] = []
html_theme_options = {
    "navigation_with_keys": False,
    "show_toc_level": 2,
    "header_links_before_dropdown": 6,
    "icon_links": [],
    "use_edit_page_button": False,
}
html_show_sourcelink = False
html_copy_source = False

sys.path.insert(0, str(ROOT / "docs"))  # _gallery, the scraper of etzd's own (non-pyplot) figures
