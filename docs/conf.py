"""Sphinx configuration of the pbrviz documentation site.

``make docs`` builds the whole site into ``docs/_build/html`` with warnings as
errors, running the figure gallery (every figure of ``pbrviz figures``);
``make docs-fast`` (and ``tests/test_docs.py``) builds it without running the
gallery (``-D plot_gallery=0``), so a broken API reference fails the tests
within a minute. The report pages (stability, accuracy, cross-check, performance) are
written at build time from the recorded JSON in ``data/`` by
``docs/_ext/pbrviz_reports.py``: a number appears once, in its JSON.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

DOCS = Path(__file__).resolve().parent
sys.path.insert(0, str(DOCS / "_ext"))

# headless: VTK renders offscreen, matplotlib draws into files
os.environ.setdefault("PYVISTA_OFF_SCREEN", "true")
os.environ.setdefault("MPLBACKEND", "Agg")

import pbrviz  # noqa: E402  (after the environment above)

project = "pbrviz"
author = "pbrviz developers"
copyright = "2026, pbrviz developers"
release = version = pbrviz.__version__

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "numpydoc",
    "myst_parser",
    "sphinx_gallery.gen_gallery",
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
root_doc = "index"
exclude_patterns = ["_build", "_generated", "**.ipynb_checkpoints", "explorer.ipynb"]
# options such as --web stay two hyphens, quotes stay straight
smartquotes = False

# --------------------------------------------------------------- MyST (the Markdown pages)
myst_enable_extensions = ["dollarmath", "deflist", "colon_fence"]
myst_heading_anchors = 3

# --------------------------------------------------------------- the API reference
autosummary_generate = True
autosummary_imported_members = True
autodoc_default_options = {"members": True, "undoc-members": False, "show-inheritance": False}
autodoc_typehints = "none"          # numpydoc's Parameters say the types
autodoc_member_order = "bysource"
# numpydoc: class pages list their methods through autodoc (no autosummary stubs per member)
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False
numpydoc_attributes_as_param_list = False

# no network on the machines that build this: no intersphinx
intersphinx_mapping: dict = {}

# --------------------------------------------------------------- generated pages
# Written before Sphinx reads anything (files whose text is unchanged are left alone):
# the report pages from data/*.json, the guide's tables from the code, the API pages
# from the modules' __all__, the gallery scripts from pbrviz.figures.FIGURES.
from pbrviz_reports import write_reports  # noqa: E402
from pbrviz_snippets import write_api_pages, write_snippets  # noqa: E402

write_reports(DOCS / "reports")
write_snippets(DOCS / "_generated" / "snippets")
write_api_pages(DOCS / "api")

# --------------------------------------------------------------- the gallery
# docs/_ext/pbrviz_gallery.py writes one script per entry of pbrviz.figures.FIGURES into
# _generated/gallery_src (each calls make_figure, the function `pbrviz figures` calls);
# sphinx-gallery runs them (make docs) or only lays them out (-D plot_gallery=0).
from pbrviz_gallery import GALLERY_SRC, write_gallery_sources  # noqa: E402

write_gallery_sources(DOCS)
sphinx_gallery_conf = {
    "examples_dirs": [str(GALLERY_SRC.relative_to(DOCS))],
    "gallery_dirs": ["gallery"],
    "filename_pattern": r"fig_",
    "image_scrapers": ("pbrviz_gallery.figure_file_scraper",),
    "download_all_examples": False,
    "remove_config_comments": True,
    "within_subsection_order": "FileNameSortKey",
    "plot_gallery": "True",
    "abort_on_example_error": True,
    "show_memory": False,
    "show_signature": False,
    "line_numbers": False,
    "reset_modules": (),
    "copyfile_regex": "",
}

# --------------------------------------------------------------- HTML
html_theme = "pydata_sphinx_theme"
html_title = "pbrviz"
html_static_path = ["_static"]
html_css_files = ["pbrviz.css"]
html_show_sourcelink = False
html_theme_options = {
    "navigation_with_keys": False,
    "show_toc_level": 2,
    "header_links_before_dropdown": 7,
    "footer_start": ["copyright"],
    "footer_end": [],
    "secondary_sidebar_items": ["page-toc"],
}
html_context = {"default_mode": "light"}
