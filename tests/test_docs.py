"""The documentation site (issue 18): built by Sphinx with warnings as errors, its gallery
run, and what it shows read back from the HTML.

The build runs every gallery script (one per registered scenario and per built-in study),
so this is a slow test; ``sphinx-build -W`` fails on any broken reference, docstring or
example.
"""

from __future__ import annotations

import re
import subprocess
import sys
from html.parser import HTMLParser
from pathlib import Path

import pandas as pd
import pytest

import distswarm

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"


class _Page(HTMLParser):
    """The text, the images and the table rows of one HTML page."""

    def __init__(self) -> None:
        super().__init__()
        self.images: list[str] = []
        self.alts: dict[str, str] = {}  # alt text -> src
        self.ids: set[str] = set()
        self.rows: list[list[str]] = []
        self.text: list[str] = []
        self._row: list[str] | None = None
        self._cell: list[str] | None = None

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if a.get("id"):
            self.ids.add(a["id"])
        if tag == "img" and a.get("src"):
            self.images.append(a["src"])
            self.alts[a.get("alt") or ""] = a["src"]
        elif tag == "tr":
            self._row = []
        elif tag in ("td", "th") and self._row is not None:
            self._cell = []

    def handle_endtag(self, tag):
        if tag in ("td", "th") and self._row is not None and self._cell is not None:
            self._row.append(" ".join("".join(self._cell).split()))
            self._cell = None
        elif tag == "tr" and self._row is not None:
            self.rows.append(self._row)
            self._row = None

    def handle_data(self, data):
        self.text.append(data)
        if self._cell is not None:
            self._cell.append(data)


def _read(path: Path) -> _Page:
    page = _Page()
    page.feed(path.read_text(encoding="utf-8"))
    return page


@pytest.fixture(scope="module")
def site(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("site")
    proc = subprocess.run(
        [sys.executable, "-m", "sphinx", "-W", "--keep-going", "-b", "html", str(DOCS), str(out)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=3000,
    )
    assert proc.returncode == 0, (proc.stdout[-3000:], proc.stderr[-6000:])
    return out


def _chapter_rows(chapter: str) -> list[str]:
    """The rows of docs/claims.md whose scenario belongs to ``chapter``, by the rule
    written here (not the site's own): the scenario name's first digit, with the
    hexagon in Ch. 4 and the named baselines in Ch. 2."""
    rows = []
    for line in (DOCS / "claims.md").read_text(encoding="utf-8").splitlines():
        if not line.startswith("| ") or line.startswith(("| scenario", "| ---")):
            continue
        name = line.split("|")[1].strip()
        digit = re.search(r"\d", name)
        ch = "4" if name.startswith("cor1") else digit.group(0) if digit else None
        if name.startswith(("vicsek", "flocking", "guidance")):
            ch = "2"
        if ch == chapter:
            rows.append(line)
    return rows


@pytest.mark.slow
def test_the_site_builds_with_its_pages(site):
    front = _read(site / "index.html")
    assert "Distance-Based Behaviors" in "".join(front.text)
    for page in (
        "getting-started",
        "cli",
        "sweeps",
        "large-swarms",
        "viewer",
        "robotarium",
        "claims",
        "mutations",
        "benchmarks",
        "testing",
        "development",
    ):
        assert (site / f"{page}.html").stat().st_size > 5_000, page
    # every image a page shows is in the site (Sphinx copies the figures it finds;
    # a Markdown image of a missing file would leave a broken <img>)
    shown = 0
    for html in site.rglob("*.html"):
        for src in _read(html).images:
            if src.startswith(("http:", "https:", "data:")):
                continue
            assert (html.parent / src.split("#")[0]).is_file(), f"{html.name}: {src}"
            shown += 1
    assert shown > 100
    for chapter in "23456":
        assert _read(site / f"chapter{chapter}.html").images, chapter


@pytest.mark.slow
@pytest.mark.parametrize("chapter", ["2", "3", "4", "5", "6"])
def test_each_chapter_page_shows_its_claims(site, chapter):
    page = _read(site / f"chapter{chapter}.html")
    wanted = _chapter_rows(chapter)
    assert wanted
    shown = [r for r in page.rows if len(r) == 5 and r[4] in ("yes", "no")]
    assert len(shown) == len(wanted)
    held = sum(line.rstrip().endswith("| yes |") for line in wanted)
    assert f"{held} of {len(wanted)} claims held" in "".join(page.text)
    # the rows are the table's, in its order: the scenario and the verdict of each
    for row, line in zip(shown, wanted, strict=True):
        cells = [c.strip() for c in re.split(r"(?<!\\)\|", line.strip().strip("|"))]
        assert row[0] == cells[0]
        assert row[4] == cells[4]


@pytest.mark.slow
def test_the_gallery_runs_every_scenario_and_study(site):
    from distswarm.experiments import STUDIES
    from distswarm.scenarios import all_scenarios

    pages = {p.stem: p for p in (site / "auto_examples").rglob("plot_*.html")}
    for name in all_scenarios():
        stem = "plot_" + re.sub(r"[^a-z0-9]+", "_", name.lower()).strip("_")
        assert stem in pages, name
        page = _read(pages[stem])
        figures = [i for i in page.images if "sphx_glr_" in i]
        assert figures, f"{name}: no figure was drawn"
        for img in figures:
            assert (pages[stem].parent / img).stat().st_size > 5_000, img
        # the claims table the example showed: a row per claim, its verdict True or False
        claims = [r for r in page.rows if r and r[-1] in ("True", "False")]
        assert claims, f"{name}: no claims table"
    for name in STUDIES:
        stem = "plot_study_" + name.replace("-", "_")
        page = _read(pages[stem])
        # the study's own committed figure, byte for byte
        src = page.alts[f"summary of the {name} study"]
        committed = (ROOT / "studies" / name / "summary.png").read_bytes()
        assert (pages[stem].parent / src).read_bytes() == committed, name
        # the task run in process: its row, with its identity and no error status
        row = {r[0]: r[1] for r in page.rows if len(r) == 2}
        assert row.get("task_id") and row.get("error") == "None", name
        # the committed summary, a row per grid point
        grid = len(pd.read_csv(ROOT / "studies" / name / "summary.csv"))
        assert sum(1 for r in page.rows if len(r) >= 3) >= grid, name


@pytest.mark.slow
def test_the_api_reference_documents_the_core(site):
    index = (site / "api" / "distswarm.html").read_text(encoding="utf-8")
    core = [n for n in distswarm.__all__ if not n.startswith("_")]
    for name in core:
        assert f"ds.{name}" in index, name
    # each core class's page documents its public methods and properties
    import inspect

    for name in core:
        obj = getattr(distswarm, name)
        if not inspect.isclass(obj):
            continue
        found = list((site / "api" / "generated").glob(f"*.{name}.html"))
        assert len(found) == 1, name
        ids = _read(found[0]).ids
        members = [
            m
            for m, v in vars(obj).items()
            if not m.startswith("_") and (inspect.isfunction(v) or isinstance(v, property))
        ]
        for m in members:
            assert any(i.endswith(f".{name}.{m}") for i in ids), f"{name}.{m}"
    page = _read(site / "api" / "generated" / "distswarm.sim.simulate.html")
    text = " ".join("".join(page.text).split())
    # numpydoc's sections rendered from the docstring, with the thesis' equation cited
    for word in ("Parameters", "Returns", "Examples", "behavior", "x0", "t_final"):
        assert word in text, word


def test_the_claims_table_keeps_a_pipe_inside_its_cell():
    """A measured value with an absolute value, ``|a − b|``, stays in its cell when the
    table is rendered (markdown-it, the parser MyST uses, as a reader of the Markdown)."""
    from markdown_it import MarkdownIt

    from distswarm.cli.reproduce import _claims_markdown
    from distswarm.scenarios import Claim

    claim = Claim(
        scenario="x", reference="eq. (1)", claim="c", measured="max |a − b| = 2", holds=False
    )
    page = _Page()
    page.feed(MarkdownIt("commonmark").enable("table").render(_claims_markdown([claim])))
    assert page.rows[-1] == ["x", "eq. (1)", "c", "max |a − b| = 2", "no"]


def test_every_markdown_table_row_has_its_header_cells():
    """A ``|`` inside a table cell (an alternative in ``"a"|"b"``, an absolute value)
    must be escaped, code spans included, or it splits the cell: GitHub and MyST both
    drop the cells past the header's count without a word."""
    bad = []
    for page in [ROOT / "README.md", *sorted(DOCS.glob("*.md"))]:
        header = None
        for k, line in enumerate(page.read_text(encoding="utf-8").splitlines(), 1):
            if not line.startswith("|"):
                header = None
                continue
            cells = len(re.findall(r"(?<!\\)\|", line.rstrip()))
            if header is None:
                header = cells
            elif cells != header:
                bad.append(f"{page.name}:{k}: {cells - 1} cells, header {header - 1}")
    assert not bad, "\n".join(bad)
