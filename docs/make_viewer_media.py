"""Regenerate the animations and viewer screenshots of docs/viewer.md (issue 17).

    distswarm reproduce --out /tmp/repro          # the scenarios' run files
    python docs/make_viewer_media.py /tmp/repro   # writes docs/viewer/<kind>.gif and .png

One run of each kind: the reproduce scenarios' files, and a 10⁵-agent large run made
here. Animations by ``distswarm.viz.animate`` (30 frames, 300 × 300); screenshots of
``distswarm view``'s page in headless Chromium (Debian's, through Playwright), at the
middle frame.
"""

from __future__ import annotations

import sys
import tempfile
import threading
from pathlib import Path

#: kind -> (scenario folder, file): one run of each kind
RUNS = {
    "aggregation": ("fig4.4b", "run.nc"),
    "leader-follower": ("fig5.2a", "run.nc"),
    "avoidance": ("fig3.7", "run.nc"),
    "pursuit": ("fig3.9", "run.nc"),
    "navigation": ("fig3.11", "run.nc"),
    "localization": ("fig6.3", "run.nc"),
    "consensus": ("fig2.2", "run.nc"),
    "vicsek": ("vicsek-fig2a", "run.nc"),
    "flocking": ("flocking-alg2", "run.nc"),
    "guidance": ("fig2.1", "run.nc"),
    "track-guidance": ("guidance-pmap", "run.nc"),
}
ARGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking", "--no-first-run"]


def main(repro: Path, out: Path) -> None:
    from playwright.sync_api import sync_playwright

    import distswarm as ds
    from distswarm.sim.large import simulate_large, uniform_start
    from distswarm.viz.animate import animate
    from distswarm.viz.server import serve

    work = Path(tempfile.mkdtemp(prefix="viewer-media-"))
    for kind, (folder, name) in RUNS.items():
        src = repro / folder / name
        if not src.is_file():
            raise SystemExit(f"{src} is missing: run distswarm reproduce --out {repro} first")
        (work / f"{kind}.nc").write_bytes(src.read_bytes())
    big = simulate_large(
        ds.Aggregation(r=1.0, s=1.2),
        uniform_start(100_000, s=1.2, rng=0),
        dt=0.05,
        steps=200,
        record_every=5,
        positions_every=2,
    )
    big.save(work / "large.nc")
    out.mkdir(parents=True, exist_ok=True)
    kinds = [*RUNS, "large"]
    for kind in kinds:
        animate(ds.load(work / f"{kind}.nc"), out / f"{kind}.gif", max_frames=30, dpi=50, fps=8)
        print("animated", kind, flush=True)
    srv = serve(work, port=0)
    threading.Thread(target=srv.serve_forever, daemon=True).start()
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path="/usr/bin/chromium", args=ARGS)
        page = b.new_page(viewport={"width": 1200, "height": 700}, bypass_csp=True)
        page.goto(srv.url)
        page.wait_for_function("window.distswarmViewer && window.distswarmViewer.state.ready")
        for kind in kinds:
            assert page.evaluate(f"window.distswarmViewer.load('{kind}.nc')"), kind
            frames = page.evaluate("window.distswarmViewer.state.frames")
            page.evaluate(f"window.distswarmViewer.seek({frames // 2})")
            page.screenshot(path=str(out / f"{kind}.png"))
            print("screenshot", kind, flush=True)
        b.close()
    srv.shutdown()


if __name__ == "__main__":
    main(Path(sys.argv[1]), Path(__file__).resolve().parent / "viewer")
