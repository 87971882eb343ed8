"""The viewer page in a real browser (issue 17, item 3): Debian's Chromium, headless,
driven by Playwright. Each run kind is loaded from its file through the server; what the
page drew (the state it exposes) is compared with the file: positions at frame k, the
s-disk edges against a brute-force O(n²) pass, born and lost edges, hover, events, the
metrics cursor. Screenshots are read back for the agents' pixels. The exported page is
opened from a file:// URL with no server.

`.ci/run` (the README's test command) installs Chromium with apt-get: it is not skipped.
"""

from __future__ import annotations

import dataclasses
import shutil
import threading

import numpy as np
import pytest
from playwright.sync_api import sync_playwright

import distswarm as ds
from distswarm.records import Event, EventKind
from distswarm.sim import DisconnectedStartWarning
from distswarm.sim.large import simulate_large, uniform_start
from distswarm.viz._unicycle import frame_overlays
from distswarm.viz.server import serve
from distswarm.viz.view import export_page
from run_kinds import run_kinds, save_kinds

CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
XSS_NAME = '<img src=x onerror="window.__xss=1">.nc'
XSS_MESSAGE = "</script><!--<script><img src=x onerror=window.__xss=2>"
#: the flags a closed network needs (no background connections) and a root user
ARGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
    "--disable-quic",
]
AGENT_RGB = np.array([31, 119, 180])


@pytest.fixture(scope="module")
def runs():
    return run_kinds(pursuit=True)


@pytest.fixture(scope="module")
def folder(runs, tmp_path_factory):
    d = tmp_path_factory.mktemp("view")
    raw = save_kinds(runs, d)
    big = simulate_large(
        ds.Aggregation(r=1.0, s=1.2),
        uniform_start(100_000, s=1.2, rng=3),
        dt=0.05,
        steps=8,
        record_every=1,
        positions_every=1,
    )
    big.save(d / "big.nc")
    rng = np.random.default_rng(4)
    a = ds.random_connected(12, r=1.0, s=1.2, rng=rng)
    b = ds.random_connected(12, r=1.0, s=1.2, rng=rng) + np.array([600.0, 400.0])
    x0 = np.vstack([a, b])
    with pytest.warns(DisconnectedStartWarning):  # two clusters, on purpose
        ds.simulate(ds.Aggregation(r=1.0, s=1.2), x0, t_final=2.0).save(d / "sparse.nc")
    far = runs["swarm"].positions.copy()
    far[:, 7] = [1e9, -1e9]  # a grid of ~1e18 cells: its keys must stay exact
    dataclasses.replace(runs["swarm"], positions=far).save(d / "far.nc")
    # markup in file names and in an event message: text in the page, never markup
    (d / XSS_NAME).write_bytes(raw)
    (d / "<!--<script>.nc").write_bytes(raw)
    swarm = runs["swarm"]
    hostile = Event(swarm.times[3], EventKind.COLLISION, 0, 1, XSS_MESSAGE)
    dataclasses.replace(swarm, events=[*swarm.events, hostile]).save(d / "hostile.nc")
    # pairs exactly at the radius (1.25 and 6.25 are exact in float32): the s-disk graph
    # keeps them (‖·‖ <= s), flocking's neighbours do not (‖·‖ < r)
    tie = np.array([[0.0, 0.0], [1.25, 0.0], [0.5, 0.75]])
    ds.simulate(ds.Aggregation(r=1.0, s=1.25), tie, t_final=0.5).save(d / "tie.nc")
    flock = runs["flocking"]
    pos = flock.positions.copy()
    pos[0, :3] = [[0.0, 0.0], [6.25, 0.0], [50.0, 50.0]]
    params = dict(flock.parameters, d=5.0, r_over_d=1.25)
    dataclasses.replace(flock, positions=pos, parameters=params).save(d / "flocktie.nc")
    return d


@pytest.fixture(scope="module")
def server(folder):
    s = serve(folder, port=0)
    threading.Thread(target=s.serve_forever, daemon=True).start()
    yield s
    s.shutdown()
    s.server_close()


@pytest.fixture(scope="module")
def browser():
    if not shutil.which(CHROMIUM):
        pytest.fail(
            "the browser tests need Debian's chromium (apt-get install chromium), as the "
            "README's test command and .ci/run install it"
        )
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=ARGS, headless=True)
        yield b
        b.close()


@pytest.fixture
def page(browser, server):
    # the page's CSP forbids eval, which Playwright's wait_for_function needs: bypassed here,
    # kept in test_the_page_runs_under_its_content_security_policy
    pg = browser.new_page(viewport={"width": 1280, "height": 800}, bypass_csp=True)
    errors = []
    pg.on("pageerror", lambda e: errors.append(str(e)))
    pg.goto(server.url)
    pg.wait_for_function("window.distswarmViewer && window.distswarmViewer.state.ready")
    yield pg
    pg.close()
    assert errors == []  # no uncaught script error on any page


def _load(pg, name):
    ok = pg.evaluate(f"window.distswarmViewer.load('{name}')")
    return ok, pg.evaluate("window.distswarmViewer.state")


def _seek(pg, k):
    assert pg.evaluate(f"window.distswarmViewer.seek({k})")
    return pg.evaluate("window.distswarmViewer.state")


def _brute_edges(x, s):
    d = np.linalg.norm(x[:, None, :] - x[None, :, :], axis=2)
    i, j = np.nonzero(np.triu(d <= s, 1))
    return set(zip(i.tolist(), j.tolist(), strict=True))


def _main_frames(res):
    kind = type(res).__name__
    if kind == "UnicycleResult":
        return res.poses[:, :, :2]
    if kind == "NavigationRun":
        return np.stack([res.evader, res.pursuer], axis=1)
    if kind == "LocalizationResult":
        return res.beliefs
    if res.system == "track-guidance":
        m = int(res.parameters["cells"])
        return np.array([np.bincount(b[b >= 0], minlength=m) / (b >= 0).sum() for b in res.bins])
    if res.system == "guidance":
        return None
    return res.positions


def test_scrub_draws_frame_k_of_the_file_for_every_kind(page, runs):
    for name, res in runs.items():
        ok, st = _load(page, f"{name}.nc")
        assert ok and st["error"] is None, (name, st)
        frames = _main_frames(res)
        F = st["frames"]
        for k in sorted({0, F // 2, F - 1}):
            st = _seek(page, k)
            assert st["frame"] == k, name
            if frames is None:
                continue
            drawn = np.array(page.evaluate("window.distswarmViewer.drawnValues()"))
            np.testing.assert_array_equal(
                drawn, frames[k].ravel().astype(np.float32), err_msg=f"{name} frame {k}"
            )


def test_drawn_edges_are_the_s_disk_graph_and_born_lost_are_highlighted(page, runs):
    res = runs["swarm"]
    s = float(res.behavior().s)
    _load(page, "swarm.nc")
    lost_total = 0
    for k in range(1, len(res.times)):
        st = _seek(page, k)
        got = np.array(page.evaluate("window.distswarmViewer.drawnEdges()")).reshape(-1, 2)
        now = _brute_edges(res.positions[k].astype(np.float32).astype(float), s)
        was = _brute_edges(res.positions[k - 1].astype(np.float32).astype(float), s)
        assert set(map(tuple, got.tolist())) == now, k
        assert st["edgeCount"] == len(now)
        assert (st["born"], st["lost"]) == (len(now - was), len(was - now)), k
        lost_total += st["lost"]
    assert lost_total == len(res.events_of("edge_lost"))  # every loss seen, none invented
    page.evaluate("window.distswarmViewer.setEdges(false)")
    assert page.evaluate("window.distswarmViewer.state")["edgeCount"] is None


@pytest.mark.parametrize("name", ["sparse.nc", "far.nc"])
def test_edges_of_a_sparse_grid_are_the_brute_force_ones(page, folder, name):
    """Two clusters 500 s apart, or one agent 10⁹ away: the page's cell list keeps its
    cells in a Map of rows there (the dense grid would be 10⁵ to 10¹⁸ times the agents)."""
    res = ds.load(folder / name)
    page.evaluate(f"window.distswarmViewer.load('{name}')")
    for k in (0, len(res.times) - 1):
        _seek(page, k)
        got = np.array(page.evaluate("window.distswarmViewer.drawnEdges()")).reshape(-1, 2)
        want = _brute_edges(res.positions[k].astype(np.float32).astype(float), 1.2)
        assert set(map(tuple, got.tolist())) == want and len(got) == len(want)
        assert len(want) > 5


def test_play_advances_and_stops_at_the_end(page):
    _load(page, "swarm.nc")
    page.evaluate("window.distswarmViewer.setSpeed(16)")
    page.click("#ds-play")
    page.wait_for_function("window.distswarmViewer.state.frame > 3")
    assert page.evaluate("window.distswarmViewer.state.playing")
    page.wait_for_function(
        "!window.distswarmViewer.state.playing && "
        "window.distswarmViewer.state.frame === window.distswarmViewer.state.frames - 1",
        timeout=60_000,
    )
    page.click("#ds-play")  # from the end, play starts over
    page.wait_for_function("window.distswarmViewer.state.playing")
    page.click("#ds-play")
    f = page.evaluate("window.distswarmViewer.state.frame")
    page.wait_for_timeout(300)
    assert page.evaluate("window.distswarmViewer.state.frame") == f  # paused stays put


def test_the_events_listed_are_the_files_and_a_click_jumps(page, runs):
    for name in ("swarm", "unicycle", "pursuit"):
        res = runs[name]
        _load(page, f"{name}.nc")
        ev = page.evaluate("window.distswarmViewer.events()")
        mine = [(e["t"], e["kind"], e["i"], e["j"]) for e in ev if e["source"] == "file"]
        want = [(e.time, e.kind.value, e.i, e.j) for e in res.events]
        assert sorted(mine) == sorted(want), name
        items = page.locator("#ds-events li")
        if not ev:
            continue
        assert items.count() == len(ev)
        items.nth(len(ev) - 1).click()
        assert page.evaluate("window.distswarmViewer.state.frame") == ev[-1]["frame"]
        assert page.evaluate("window.distswarmViewer.cursorTime()") == pytest.approx(
            res.times[ev[-1]["frame"]]
        )


def test_timeline_and_metric_clicks_jump_to_the_time(page, runs):
    res = runs["swarm"]
    _load(page, "swarm.nc")
    box = page.locator("#ds-timeline").bounding_box()
    page.mouse.click(box["x"] + 4 + 0.5 * (box["width"] - 8), box["y"] + box["height"] / 2)
    t = res.times
    k = page.evaluate("window.distswarmViewer.state.frame")
    assert abs(t[k] - 0.5 * (t[0] + t[-1])) <= np.max(np.diff(t))
    plot = page.locator("#ds-metrics .ds-metric .u-over").first
    b = plot.bounding_box()
    page.mouse.move(b["x"] + 0.25 * b["width"], b["y"] + b["height"] / 2)
    page.mouse.click(b["x"] + 0.25 * b["width"], b["y"] + b["height"] / 2)
    k2 = page.evaluate("window.distswarmViewer.state.frame")
    assert k2 != k and abs(t[k2] - (t[0] + 0.25 * (t[-1] - t[0]))) <= 2 * np.max(np.diff(t))
    assert page.evaluate("window.distswarmViewer.cursorTime()") == t[k2]


def test_each_metric_says_its_value_at_the_frame(page, runs):
    res = runs["swarm"]
    _load(page, "swarm.nc")
    for k in (0, 7, len(res.times) - 1):
        _seek(page, k)
        titles = page.locator("#ds-metrics .u-title").all_text_contents()
        assert f"edges: {int(res.edge_count[k])}" in titles, (k, titles)
        assert f"connected: {int(res.connected[k])}" in titles


def test_hover_names_the_agent_its_degree_and_speed(page, runs):
    res = runs["swarm"]
    s = float(res.behavior().s)
    _load(page, "swarm.nc")
    k = 5
    _seek(page, k)
    x = res.positions[k].astype(np.float32).astype(float)
    speed = np.linalg.norm(res.positions[k + 1] - res.positions[k], axis=1) / (
        res.times[k + 1] - res.times[k]
    )
    box = page.locator("#ds-view").bounding_box()
    for i in range(res.n):
        X, Y = page.evaluate(f"window.distswarmViewer.screenOf({i})")
        page.mouse.move(box["x"] + X, box["y"] + Y)
        hover = page.evaluate("window.distswarmViewer.state.hover")
        degree = int((np.linalg.norm(x - x[i], axis=1) <= s).sum() - 1)
        assert hover["id"] == i and hover["degree"] == degree, i
        assert hover["speed"] == pytest.approx(speed[i], rel=1e-6)
        tip = page.locator("#ds-tip")
        assert tip.is_visible() and f"agent {i} · degree {degree}" in tip.text_content()


def _shot(page):
    import io

    from PIL import Image

    png = page.locator("#ds-view").screenshot()
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)


def test_screenshot_shows_the_agents_where_the_page_says(page, runs):
    for name in ("swarm", "flocking", "vicsek"):
        res = runs[name]
        _load(page, f"{name}.nc")
        _seek(page, 1)
        img = _shot(page)
        assert (np.abs(img - 255).sum(axis=2) > 30).mean() > 0.001, name  # not blank
        for i in range(res.n):
            X, Y = page.evaluate(f"window.distswarmViewer.screenOf({i})")
            px = img[round(Y), round(X)]
            roles = page.evaluate("window.distswarmViewer.meta().roles")
            if any(i in v for v in roles.values()):
                continue
            assert np.abs(px - AGENT_RGB).max() <= 40, (name, i, px)


def test_a_large_run_is_paged_and_drawn_at_1e5_agents(page, folder):
    res = ds.load(folder / "big.nc")
    ok, st = _load(page, "big.nc")
    meta = page.evaluate("window.distswarmViewer.meta()")
    assert ok and meta["width"] == 100_000 and meta["chunk"] < meta["frames"]
    assert st["chunksHeld"] == 1  # only what frame 0 needs was fetched
    k = meta["frames"] - 1
    _seek(page, k)
    drawn = np.array(page.evaluate("window.distswarmViewer.drawnValues()"))
    np.testing.assert_array_equal(drawn, res.positions[k].ravel().astype(np.float32))
    img = _shot(page)
    assert (np.abs(img - AGENT_RGB).max(axis=2) <= 2).mean() > 0.01  # agents' pixels drawn
    assert page.evaluate("window.distswarmViewer.state.edgeCount") is None  # off above 2e4


def test_bad_files_and_missing_positions_say_so(page, folder, tmp_path):
    ok, st = _load(page, "truncated.nc")
    assert not ok and "is not a netCDF-4 run file" in st["error"]
    msg = page.locator("#ds-missing")
    assert msg.is_visible() and "is not a netCDF-4 run file" in msg.text_content()
    ok, st = _load(page, "../../etc/passwd")
    assert not ok and "not a file this viewer was given" in st["error"]


def test_exported_page_works_from_a_file_url_with_no_server(browser, runs, tmp_path):
    import dataclasses

    res = runs["swarm"]
    path, kept = export_page(res, tmp_path / "page.html")
    pg = browser.new_page(bypass_csp=True)
    errors = []
    pg.on("pageerror", lambda e: errors.append(str(e)))
    requests = []
    pg.on("request", lambda r: requests.append(r.url))
    pg.goto(path.as_uri())
    pg.wait_for_function("window.distswarmViewer && window.distswarmViewer.state.ready")
    assert pg.evaluate("window.distswarmViewer.state.frames") == kept == len(res.times)
    k = kept - 1
    assert pg.evaluate(f"window.distswarmViewer.seek({k})")
    drawn = np.array(pg.evaluate("window.distswarmViewer.drawnValues()"))
    np.testing.assert_array_equal(drawn, res.positions[k].ravel().astype(np.float32))
    assert all(u.startswith("file://") for u in requests), requests  # nothing fetched
    # a run with nothing to draw: the exported page says so
    big = simulate_large(
        ds.Aggregation(r=1.0, s=1.2), uniform_start(300, s=1.2, rng=0), dt=0.05, steps=3
    )
    bare = dataclasses.replace(
        big, positions=np.zeros((0, 300, 2)), position_steps=np.zeros(0, dtype=int)
    )
    path, _ = export_page(bare, tmp_path / "bare.html")
    pg.goto(path.as_uri())
    pg.wait_for_function("window.distswarmViewer.state.ready")
    assert "kept no positions" in pg.locator("#ds-missing").text_content()
    pg.close()
    assert errors == []


def test_markup_in_names_and_messages_stays_text(page, browser, folder, tmp_path):
    opts = page.locator("#ds-file option").all_text_contents()
    assert XSS_NAME in opts and "<!--<script>.nc" in opts
    ok, st = _load(page, XSS_NAME)
    assert ok and st["error"] is None
    ok, _ = _load(page, "<!--<script>.nc")
    assert ok
    ok, _ = _load(page, "hostile.nc")
    assert ok
    items = page.locator("#ds-events li").all_text_contents()
    assert any(XSS_MESSAGE in t for t in items)
    assert page.evaluate("window.__xss") is None
    res = ds.load(folder / "hostile.nc")
    path, _ = export_page(res, tmp_path / "hostile.html")
    pg = browser.new_page(bypass_csp=True)
    pg.goto(path.as_uri())
    pg.wait_for_function("window.distswarmViewer && window.distswarmViewer.state.ready")
    assert pg.evaluate("window.__xss") is None
    assert pg.evaluate("window.distswarmViewer.events().length") == len(res.events)
    pg.close()


def test_ties_follow_each_graphs_rule(page):
    _load(page, "tie.nc")
    edges = page.evaluate("window.distswarmViewer.drawnEdges()")
    assert [0, 1] == edges[:2] or (0, 1) in set(zip(edges[::2], edges[1::2], strict=True))
    _load(page, "flocktie.nc")
    _seek(page, 0)
    pairs = set(zip(*[iter(page.evaluate("window.distswarmViewer.drawnEdges()"))] * 2, strict=True))
    assert (0, 1) not in pairs and page.evaluate("window.distswarmViewer.meta().strict")


def test_overlays_drawn_are_the_frames(page, runs):
    """B_ep, the guard set and the leader's reference: what the page drew at frame k is
    frame k's, and its pixels are where the page says."""
    res = runs["pursuit"]
    _load(page, "pursuit.nc")
    R = res.parameters["R_pz"]
    for k in (3, len(res.times) // 2, len(res.times) - 2):
        _seek(page, k)
        over = page.evaluate("window.distswarmViewer.drawnOverlay()")
        want = frame_overlays(res, k)
        np.testing.assert_allclose(np.array(over["arcs"]), np.array(want["arcs"]), atol=1e-6)
        np.testing.assert_allclose(np.array(over["lines"][0]), want["guard"][0], atol=1e-6)
        x, y, r, a, b = want["arcs"][0]
        mid = a + ((b - a) % (2 * np.pi)) / 2
        X, Y = page.evaluate(
            f"window.distswarmViewer.toScreen({x + r * np.cos(mid)}, {y + r * np.sin(mid)})"
        )
        img = _shot(page)
        patch = img[round(Y) - 1 : round(Y) + 2, round(X) - 1 : round(X) + 2].reshape(-1, 3)
        assert any(p[0] > 180 and p[1] < 90 and p[2] < 90 for p in patch), (k, patch)
        assert r == pytest.approx(1.6 * R)
    lead = runs["leader"]
    _load(page, "leader.nc")
    k = len(lead.times) - 1
    _seek(page, k)
    (pt,) = page.evaluate("window.distswarmViewer.drawnOverlay()")["points"]
    want = lead.positions[0, 2] + max(lead.times[k] - 0.5, 0.0) * np.array([0.3, 0.1])
    np.testing.assert_allclose(pt[:2], want, atol=1e-9)
    _load(page, "localization.nc")
    loc = runs["localization"]
    for k in (0, 5, len(loc.times) - 1):
        _seek(page, k)
        assert page.evaluate("window.distswarmViewer.drawnMarker()") == loc.cells[k + 1]


def test_the_page_runs_under_its_content_security_policy(browser, server, runs, tmp_path):
    """No bypass: the served page and an exported one load and draw with their CSP (no
    eval, no other origin), and the browser reports no violation."""
    path, _ = export_page(runs["swarm"], tmp_path / "page.html")
    for url in (server.url, path.as_uri()):
        pg = browser.new_page()
        said = []
        pg.on("console", lambda m, said=said: said.append(m.text))
        pg.goto(url)
        for _ in range(200):
            if pg.evaluate("window.distswarmViewer && window.distswarmViewer.state.ready"):
                break
            pg.wait_for_timeout(50)
        st = pg.evaluate("window.distswarmViewer.state")
        assert st["ready"] and st["error"] is None and st["draws"] >= 1, (url, st)
        assert not [m for m in said if "Content Security Policy" in m], said
        pg.close()
