"""Sphinx configuration of distswarm's documentation site.

Build it, warnings as errors (``tests/test_docs.py`` does, in the slow set that
``.ci/run`` runs)::

    pip install '.[docs]'
    sphinx-build -W --keep-going -b html docs docs/_build/html

The gallery (``examples/``) runs every ``plot_*.py`` script while the site builds; the
claims tables per chapter are cut from ``docs/claims.md``, the table ``distswarm
reproduce`` writes.
"""

from __future__ import annotations

import os
import re
import sys
from pathlib import Path

import distswarm

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
os.environ.setdefault("MPLBACKEND", "Agg")
sys.path.insert(0, str(HERE))  # the gallery's image scraper, sg_figures.py

project = "distswarm"
author = "distswarm developers"
copyright = "2026, distswarm developers"
release = version = distswarm.__version__

templates_path = ["_templates"]
extensions = [
    "myst_parser",
    "numpydoc",
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "sphinx_gallery.gen_gallery",
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
root_doc = "index"
exclude_patterns = [
    "_build",
    "**/README.md",
    "figures/issue22/*",
    "auto_examples/**/*.ipynb",
    "auto_examples/**/*.py",
    "auto_examples/**/*.zip",
    "auto_examples/**/*.json",
    "auto_examples/**/*.md5",
    "auto_examples/**/*.codeobj.json",
]
myst_enable_extensions = ["dollarmath", "colon_fence"]
myst_heading_anchors = 3
suppress_warnings = ["myst.header"]  # the pages are cut from the README: a page may start at ##

html_theme = "pydata_sphinx_theme"
html_title = f"distswarm {version}"
html_theme_options = {
    "navigation_depth": 2,
    "show_toc_level": 2,
    "navbar_align": "left",
    "header_links_before_dropdown": 4,
    "footer_start": ["copyright"],
    "footer_end": ["sphinx-version"],
}
html_show_sourcelink = False
# the left sidebar only where a section has pages to list (the API, the gallery)
html_sidebars = {page.stem: [] for page in HERE.glob("*.md")}  # the top-level pages

# numpydoc: the docstrings' sections; autosummary writes one page per public object
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False
numpydoc_validation_checks: set[str] = set()  # validated in tests/test_docstrings.py
autosummary_imported_members = False
autodoc_typehints = "none"

sphinx_gallery_conf = {
    "examples_dirs": "../examples",
    "gallery_dirs": "auto_examples",
    "filename_pattern": r"/plot_",  # run the gallery scripts; 01_ … 04_ are shown, tests run them
    "ignore_pattern": r"__init__\.py|tour\.ipynb",
    "download_all_examples": False,
    "remove_config_comments": True,
    "abort_on_example_error": True,
    "only_warn_on_example_error": False,
    "matplotlib_animations": False,
    "image_scrapers": ("matplotlib", "sg_figures"),
    "within_subsection_order": "FileNameSortKey",
    "subsection_order": [
        f"../examples/{d}" for d in ("ch4", "ch5", "ch3", "ch6", "ch2", "studies")
    ],
    "show_memory": False,
    "capture_repr": ("_repr_html_", "__repr__"),
    "line_numbers": False,
    "plot_gallery": "True",
}

CHAPTERS = ("2", "3", "4", "5", "6")  # the pages chapter2.md ... chapter6.md


def chapter_of(row: str) -> str | None:
    """The thesis chapter a claims row belongs to, from its scenario name (``fig4.4a``,
    ``eq5.3-mixed``, ``cor1-hexagon``, ``vicsek-fig2a``, ...)."""
    name = row.split("|")[1].strip()
    m = re.match(r"(?:fig|eq)(\d)", name)
    if m:
        return m.group(1)
    if name.startswith("cor1"):
        return "4"
    if name.startswith(("vicsek", "flocking", "guidance")):
        return "2"
    return None


def write_claims_tables() -> None:
    """``docs/_generated/claims-chapterN.md``: the rows of ``docs/claims.md`` of chapter N."""
    lines = (HERE / "claims.md").read_text(encoding="utf-8").splitlines()
    header = [ln for ln in lines if ln.startswith("| scenario") or ln.startswith("| ---")]
    rows: dict[str, list[str]] = {c: [] for c in CHAPTERS}
    for ln in lines:
        if ln.startswith("| ") and ln not in header:
            ch = chapter_of(ln)
            if ch is None:
                raise ValueError(f"docs/claims.md: no chapter for the row {ln[:60]!r}")
            rows[ch].append(ln)
    out = HERE / "_generated"
    out.mkdir(exist_ok=True)
    for ch, body in rows.items():
        held = sum(r.rstrip().endswith("| yes |") for r in body)
        text = "\n".join(
            [
                f"{held} of {len(body)} claims held in the run of `distswarm reproduce`.",
                "",
                *header,
                *body,
                "",
            ]
        )
        _write_if_changed(out / f"claims-chapter{ch}.md", text)


def _public_modules() -> list[str]:
    """distswarm's public modules, shallowest first (no path part after the root
    starts with ``_``)."""
    import pkgutil

    names = [
        info.name
        for info in pkgutil.walk_packages(distswarm.__path__, "distswarm.")
        if not any(part.startswith("_") for part in info.name.split(".")[1:])
    ]
    return ["distswarm", *sorted(names, key=lambda n: (n.count("."), n))]


def api_owners() -> dict[str, list[str]]:
    """Each public function and class documented once: at the shallowest public module
    below the root whose ``__all__`` lists it (the root for the core-only names)."""
    import importlib
    import inspect

    owner: dict[int, tuple[str, str]] = {}
    for modname in [*_public_modules()[1:], "distswarm"]:
        mod = importlib.import_module(modname)
        for name in getattr(mod, "__all__", []):
            obj = getattr(mod, name)
            if not (inspect.isclass(obj) or inspect.isfunction(obj)):
                continue
            if not (getattr(obj, "__module__", "") or "").startswith("distswarm"):
                continue
            owner.setdefault(id(obj), (modname, name))
    pages: dict[str, list[str]] = {}
    for modname, name in owner.values():
        pages.setdefault(modname, []).append(name)
    return pages


def write_api_pages() -> None:
    """``docs/api/<module>.rst``: each public module's own objects, through autosummary
    (one generated page per object, from its numpydoc docstring)."""
    import importlib

    out = HERE / "api"
    out.mkdir(exist_ok=True)
    pages = api_owners()
    # a page autosummary wrote for an object that is gone would fail the build
    wanted = {f"{m}.{n}.rst" for m, names in pages.items() for n in names}
    for stale in (out / "generated").glob("*.rst"):
        if stale.name not in wanted:
            stale.unlink()
    for stale in out.glob("*.rst"):
        if stale.stem not in pages and stale.stem not in ("index", "distswarm"):
            stale.unlink()
    order = [m for m in _public_modules() if m in pages]
    for modname in order:
        mod = importlib.import_module(modname)
        names = [n for n in mod.__all__ if n in pages[modname]]  # in __all__'s order
        lines = [
            modname,
            "=" * len(modname),
            "",
            f".. automodule:: {modname}",
            "   :no-members:",
            "",
            f".. currentmodule:: {modname}",
            "",
            ".. autosummary::",
            "   :toctree: generated",
            "   :nosignatures:",
            "",
            *[f"   {n}" for n in names],
            "",
        ]
        _write_if_changed(out / f"{modname}.rst", "\n".join(lines))
    where = {name: m for m, names in pages.items() for name in names}
    core = [n for n in distswarm.__all__ if not n.startswith("_")]
    rows = [f"   * - ``ds.{n}``\n     - :obj:`{where[n]}.{n}`" for n in core]
    top = [
        "distswarm (the core)",
        "====================",
        "",
        ".. automodule:: distswarm",
        "   :no-members:",
        "",
        f"``import distswarm as ds`` gives these {len(core)} names; each is documented "
        "in its subpackage.",
        "",
        ".. list-table::",
        "   :header-rows: 1",
        "",
        "   * - name",
        "     - documented at",
        *rows,
        "",
    ]
    _write_if_changed(out / "distswarm.rst", "\n".join(top))
    order = ["distswarm", *order]
    index = [
        "API reference",
        "=============",
        "",
        "Every public function and class, from its docstring (numpydoc). Each is listed "
        "once, under the shallowest public module that exports it; ``distswarm`` holds the "
        "core that ``import distswarm as ds`` gives, and the subpackages are namespaces "
        "(``ds.graphs``, ``ds.sim``, ...).",
        "",
        ".. toctree::",
        "   :maxdepth: 1",
        "",
        *[f"   {m}" for m in order],
        "",
    ]
    _write_if_changed(out / "index.rst", "\n".join(index))


def _write_if_changed(path: Path, text: str) -> None:
    if not path.exists() or path.read_text(encoding="utf-8") != text:
        path.write_text(text, encoding="utf-8")


# the generated pages exist before Sphinx looks for sources; autosummary is given the API
# pages by name (it writes one page per object into docs/api/generated/)
write_claims_tables()
write_api_pages()
autosummary_generate = sorted(str(p.relative_to(HERE)) for p in (HERE / "api").glob("*.rst"))
