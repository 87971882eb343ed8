"""A sphinx-gallery image scraper for the figures distswarm's ``viz`` returns.

``distswarm.viz`` builds ``matplotlib.figure.Figure`` objects that pyplot does not
manage (a library must not open windows), so the stock matplotlib scraper does not
see them. This one saves every such figure an example block leaves in its globals,
once. sphinx-gallery finds it by the module name in ``image_scrapers`` (it calls
:func:`_get_sg_image_scraper`).
"""

from __future__ import annotations

from pathlib import PurePosixPath

from matplotlib.figure import Figure
from sphinx_gallery.scrapers import figure_rst


class DistswarmFigureScraper:
    """Save the unsaved ``Figure`` objects of an example's globals, in creation order."""

    def __repr__(self) -> str:  # a stable repr: sphinx-gallery hashes its configuration
        return "DistswarmFigureScraper"

    def __call__(self, block, block_vars, gallery_conf) -> str:
        figures = [
            v
            for v in block_vars["example_globals"].values()
            if isinstance(v, Figure) and not getattr(v, "_distswarm_scraped", False)
        ]
        paths = []
        for fig, path in zip(figures, block_vars["image_path_iterator"], strict=False):
            fig.savefig(path, dpi=90)
            fig._distswarm_scraped = True
            paths.append(PurePosixPath(path))
        return figure_rst(paths, gallery_conf["src_dir"]) if paths else ""


def _get_sg_image_scraper():
    """The scraper sphinx-gallery asks this module for."""
    return DistswarmFigureScraper()
