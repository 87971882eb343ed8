"""Benchmark: the browser viewer's frame time and the animation writer's frames per second.

Run from the repository root after installing distswarm with its test extras (Playwright)
and Debian's chromium:

    python benchmarks/viewer_bench.py [--frames 20]

Viewer: a large run of n = 10³, 10⁴ and 10⁵ agents (positions at every step), served by
``distswarm view``'s server on loopback and opened in headless Chromium; the page's own
``bench(k)`` draws k frames already fetched and returns the mean milliseconds per frame
(everything a frame costs the page: canvas, s-disk edges when on, timeline, the metric
cursors), with edges off and on; "seek, paged" is a scrub to a frame whose chunk is not
yet in the page (fetch, decode, draw). Animation: ``distswarm.viz.animate`` writing a GIF
and an MP4 of a 50-agent run and of the 10⁵-agent run (50,000 drawn), frames per second
of the whole write. Prints Markdown tables.
"""

from __future__ import annotations

import argparse
import platform
import tempfile
import threading
import time
from pathlib import Path

ARGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
    "--disable-quic",
]


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--frames", type=int, default=20, help="frames drawn per measurement")
    args = ap.parse_args()
    import numpy as np
    from playwright.sync_api import sync_playwright

    import distswarm as ds
    from distswarm.sim.large import simulate_large, uniform_start
    from distswarm.viz.animate import animate
    from distswarm.viz.server import serve

    tmp = Path(tempfile.mkdtemp(prefix="viewer-bench-"))
    runs = {}
    for n in (10**3, 10**4, 10**5):
        res = simulate_large(
            ds.Aggregation(r=1.0, s=1.2),
            uniform_start(n, s=1.2, rng=0),
            dt=0.05,
            steps=2 * args.frames,
            record_every=1,
            positions_every=1,
        )
        runs[n] = res.save(tmp / f"n{n}.nc")
    srv = serve(tmp, port=0)
    threading.Thread(target=srv.serve_forever, daemon=True).start()
    rows = []
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path="/usr/bin/chromium", args=ARGS)
        version = b.version
        page = b.new_page(viewport={"width": 1280, "height": 800}, bypass_csp=True)
        page.goto(srv.url)
        page.wait_for_function("window.distswarmViewer && window.distswarmViewer.state.ready")
        for n, path in runs.items():
            page.evaluate(f"window.distswarmViewer.load('{path.name}')")
            meta = page.evaluate("window.distswarmViewer.meta()")
            out = {}
            for edges in (False, True):
                page.evaluate(f"window.distswarmViewer.setEdges({str(edges).lower()})")
                page.evaluate(f"window.distswarmViewer.bench({args.frames})")  # warm-up
                out[edges] = page.evaluate(f"window.distswarmViewer.bench({args.frames})")
            page.evaluate("window.distswarmViewer.setEdges(false)")
            far = meta["frames"] - 1  # not yet fetched: the bench drew the first frames
            t = time.perf_counter()
            page.evaluate(f"window.distswarmViewer.seek({far})")
            seek = 1e3 * (time.perf_counter() - t)
            rows.append((n, meta["chunk"], out[False], out[True], seek))
        b.close()
    srv.shutdown()

    print(f"Chromium {version}, headless, software rendering; {platform.processor() or ''}")
    print()
    print(
        "| agents | frames per chunk | draw, edges off (ms) | draw, edges on (ms) |"
        " seek, paged (ms) |"
    )
    print("| --- | --- | --- | --- | --- |")
    for n, chunk, off, on, seek in rows:
        print(f"| {n:,} | {chunk} | {off:.1f} | {on:.1f} | {seek:.0f} |")

    x0 = ds.random_connected(50, r=1.0, s=1.2, rng=np.random.default_rng(0))
    small = ds.simulate(ds.Aggregation(r=1.0, s=1.2), x0, t_final=20.0)
    arows = []
    for name, res in (("n = 50 swarm", small), ("n = 10⁵ large", ds.load(runs[10**5]))):
        for suffix in (".gif", ".mp4"):
            frames = min(60, res.positions.shape[0])
            t = time.perf_counter()
            animate(res, tmp / f"a{suffix}", max_frames=frames)
            dt = time.perf_counter() - t
            arows.append((name, suffix, frames, frames / dt))
    print()
    print("| run | format | frames | frames per second |")
    print("| --- | --- | --- | --- |")
    for name, suffix, frames, fps in arows:
        print(f"| {name} | {suffix} | {frames} | {fps:.1f} |")


if __name__ == "__main__":
    main()
