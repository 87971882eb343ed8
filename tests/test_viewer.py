"""The viewer's data and server (issue 17, item 2), without a browser: what the page is
sent against the files, B_ep and the guard set against brute force and geometry, the
exported page read back, the server's refusals, the CLI. The page itself is tested in
Chromium (tests/test_viewer_browser.py)."""

from __future__ import annotations

import base64
import json
import math
import re
import socket
import subprocess
import sys
import threading
import urllib.error
import urllib.request

import numpy as np
import pytest

import distswarm as ds
from distswarm.errors import ParameterError
from distswarm.viz import server as srv_mod
from distswarm.viz._unicycle import frame_overlays
from distswarm.viz.server import serve
from distswarm.viz.view import clean_json, export_page, json_for_script, scene
from run_kinds import run_kinds, save_kinds


@pytest.fixture(scope="module")
def runs():
    return run_kinds(pursuit=True)


@pytest.fixture(scope="module")
def folder(runs, tmp_path_factory):
    d = tmp_path_factory.mktemp("runs")
    save_kinds(runs, d)
    (d / "notes.txt").write_text("not a run")
    return d


def _decode(sc, data: bytes) -> np.ndarray:
    return np.frombuffer(data, dtype="<f4").reshape(-1, sc.block)


def _file_frames(res):
    """Each frame's main array as the file has it (independent of the scene code)."""
    kind = type(res).__name__
    if kind == "SimulationResult" or kind == "LargeRunResult":
        return np.asarray(res.positions)
    if kind == "UnicycleResult":
        return np.asarray(res.poses)[:, :, :2]
    if kind == "NavigationRun":
        return np.stack([res.evader, res.pursuer], axis=1)
    if kind == "LocalizationResult":
        return np.asarray(res.beliefs)
    if res.system == "track-guidance":
        m = int(res.parameters["cells"])
        return np.array([np.bincount(b[b >= 0], minlength=m) / (b >= 0).sum() for b in res.bins])
    if res.system == "guidance":
        return None  # drawn in their bins: checked in test_guidance_agents_are_in_their_bins
    return np.asarray(res.positions)


def test_every_kind_sends_its_file_frames_as_float32(runs):
    for name, res in runs.items():
        sc = scene(res)
        meta = sc.meta()
        json.dumps(clean_json(meta), allow_nan=False)  # what the page parses
        want = _file_frames(res)
        got = _decode(sc, sc.frames(0, sc.frame_count))
        assert got.shape[0] == sc.frame_count == meta["frames"] == len(meta["times"]), name
        if want is None:
            continue
        w = want.reshape(want.shape[0], -1).astype("<f4")
        np.testing.assert_array_equal(got[:, : w.shape[1]], w, err_msg=name)
        # paging: any window is the same rows
        k = sc.frame_count // 2
        np.testing.assert_array_equal(_decode(sc, sc.frames(k, 3)), got[k : k + 3], err_msg=name)


def test_the_speed_field_is_the_files(runs):
    res = runs["unicycle"]
    sc = scene(res)
    got = _decode(sc, sc.frames(0, sc.frame_count))
    o = 2 * sc.width
    np.testing.assert_array_equal(got[:, o : o + sc.width], np.nan_to_num(res.speed).astype("<f4"))
    res = runs["swarm"]  # no speed in the file: the step between records, by a loop
    sc = scene(res)
    got = _decode(sc, sc.frames(0, sc.frame_count))[:, 2 * sc.width :]
    x, t = res.positions, res.times
    for k in (0, 3, len(t) - 1):
        a, b = (k, k + 1) if k + 1 < len(t) else (k - 1, k)
        for i in range(res.n):
            v = math.dist(x[b, i], x[a, i]) / (t[b] - t[a])
            assert got[k, i] == pytest.approx(v, rel=1e-6)


def test_guidance_agents_are_in_their_bins(runs):
    res = runs["guidance"]
    sc = scene(res)
    got = _decode(sc, sc.frames(0, sc.frame_count))[:, : 2 * sc.width].reshape(
        sc.frame_count, -1, 2
    )
    cols = int(res.parameters["cols"])
    b = res.bins
    live = b >= 0
    np.testing.assert_array_equal(np.floor(got[..., 0])[live], (b % cols)[live])
    np.testing.assert_array_equal(np.floor(got[..., 1])[live], (b // cols)[live])
    assert np.isnan(got[~live]).all()
    keep_out = np.flatnonzero(np.asarray(res.arrays["keep_out"]).ravel())
    assert len(sc.meta()["shapes"]) == keep_out.size


def test_events_are_the_files_and_point_at_the_first_frame_after(runs):
    for name, res in runs.items():
        meta = scene(res).meta()
        mine = [e for e in meta["events"] if e["source"] == "file"]
        file = sorted(res.events, key=lambda e: e.time) if name == "unicycle" else res.events
        assert [(e["t"], e["kind"], e["i"], e["j"]) for e in mine] == [
            (e.time, e.kind.value, e.i, e.j) for e in file
        ], name
        t = np.asarray(meta["times"])
        for e in meta["events"]:
            k = e["frame"]
            if e["t"] <= t[-1]:
                assert t[k] >= e["t"] - 1e-9 and (k == 0 or t[k - 1] < e["t"]), (name, e)
    assert any(e["kind"] == "edge_lost" for e in scene(runs["swarm"]).meta()["events"])


def test_avoidance_events_are_the_switches_of_nu(runs):
    for name in ("unicycle", "pursuit"):
        res = runs[name]
        got = [
            (e["t"], e["kind"])
            for e in scene(res).meta()["events"]
            if e["kind"].startswith("avoidance")
        ]
        nu = res.info["nu"][:, 0]
        want, state = [], False
        for k, v in enumerate(nu):  # a loop over the records, the last one has no input
            if not np.isfinite(v):
                continue
            if (v > 0.5) != state:
                state = v > 0.5
                want.append((res.times[k], "avoidance_on" if state else "avoidance_off"))
        assert got == want and got, name


def test_the_leader_and_its_reference_point(runs):
    """A Step reference from t0 = 0.5: the point is x_ℓ(0) + v·max(0, t − t0) (closed
    form); a stubborn leader moves at u_ref exactly (§5.3), so it sits on the point."""
    res = runs["leader"]
    meta = scene(res).meta()
    assert meta["roles"] == {"leader": [2]}
    t = np.asarray(meta["times"])
    want = res.positions[0, 2] + np.outer(np.maximum(t - 0.5, 0.0), [0.3, 0.1])
    got = np.array([o["points"][0][:2] for o in meta["overlays"]])
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)
    np.testing.assert_allclose(res.positions[:, 2], want, atol=1e-6)
    path = np.asarray(next(s["points"] for s in meta["shapes"] if s["type"] == "path"))
    np.testing.assert_allclose(path[[0, -1]], want[[0, -1]], atol=1e-6)


def test_localization_bumps_are_events(runs):
    res = runs["localization"]
    ev = [e["t"] for e in scene(res).meta()["events"] if e["kind"] == "bump"]
    assert ev == [float(k + 1) for k in np.flatnonzero(res.observations)]


def _collides(qe, ve, beta, qp, vp, R):
    """Brute force: does an evader heading ``beta`` come within R of a neighbour moving
    straight (closest approach of two straight lines, for t >= 0)?"""
    for q, v in zip(qp, vp, strict=True):
        dq = q - qe
        dv = v - ve * np.array([math.cos(beta), math.sin(beta)])
        tau = max(0.0, -float(dq @ dv) / max(float(dv @ dv), 1e-300))
        if np.linalg.norm(dq + tau * dv) < R:
            return True
    return False


def _inside(arcs, beta):
    for _, _, _, a, b in arcs:
        if (beta - a) % (2 * math.pi) <= (b - a) % (2 * math.pi):
            return True
    return False


def _near_end(arcs, beta, eps=1e-3):
    return any(abs(math.remainder(beta - e, 2 * math.pi)) < eps for arc in arcs for e in arc[3:])


def test_b_ep_arcs_are_the_collision_headings_by_brute_force(runs):
    checked = 0
    for name in ("unicycle", "pursuit"):
        res = runs[name]
        R = res.parameters["R_pz"]
        for k in range(0, len(res.times) - 1, 4):
            arcs = frame_overlays(res, k)["arcs"]
            P = res.poses[k]
            vp = res.speed[k, 1:, None] * np.column_stack([np.cos(P[1:, 2]), np.sin(P[1:, 2])])
            for beta in np.linspace(-math.pi, math.pi, 360, endpoint=False):
                if _near_end(arcs, beta):
                    continue
                hit = _collides(P[0, :2], res.speed[k, 0], beta, P[1:, :2], vp, R)
                assert hit == _inside(arcs, beta), (name, k, beta)
            checked += bool(arcs)
    assert checked >= 5  # frames where B_ep is not empty


def test_guard_set_points_put_w_on_a_tangent_of_the_protected_zone(runs):
    res = runs["pursuit"]
    R = res.parameters["R_pz"]
    lines = 0
    for k in range(0, len(res.times) - 1, 5):
        e, p = res.poses[k]
        ve, vp = res.speed[k]
        rel = p[2] - e[2]
        w = np.array([ve - vp * math.cos(rel), -vp * math.sin(rel)])  # evader - pursuer, frame
        for line in frame_overlays(res, k)["guard"]:
            lines += 1
            c, s = math.cos(e[2]), math.sin(e[2])
            d = line - e[:2]
            q = np.column_stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]])
            # the ray from the evader along w' touches the circle R_pz about the pursuer
            dist = np.abs(w[0] * q[:, 1] - w[1] * q[:, 0]) / np.linalg.norm(w)
            np.testing.assert_allclose(dist, R, rtol=1e-9)
            assert (q @ w > 0).all()
            assert (np.linalg.norm(q, axis=1) > R).all()
            # the run's side: angle(w') = bearing + side·asin(R/d) (eq. 3.16), so w' is
            # counter-clockwise of q' for side +1
            side = res.parameters["side"]
            assert (np.sign(q[:, 0] * w[1] - q[:, 1] * w[0]) == side).all()
    assert lines >= 3


def test_the_forcing_pursuer_rides_the_drawn_guard_set(runs):
    """While it forces (Fig. 3.9: the evader held on a boundary of B_ep), the pursuer is on
    C: its distance to the curve drawn for its frame stays a small part of R_pz."""
    res = runs["pursuit"]
    R = res.parameters["R_pz"]
    gaps = []
    for k in np.flatnonzero((res.times >= 1.0) & (res.times < res.times[-1])):
        (line,) = frame_overlays(res, k)["guard"]
        p = res.poses[k, 1, :2]
        a, b = line[:-1], line[1:]
        u = np.clip(((p - a) * (b - a)).sum(1) / ((b - a) ** 2).sum(1), 0, 1)
        gaps.append(np.linalg.norm(a + u[:, None] * (b - a) - p, axis=1).min())
    assert len(gaps) >= 10 and max(gaps) < 0.25 * R, max(gaps)


def test_exported_page_holds_the_frames_and_decimates_to_fit(runs, tmp_path):
    res = runs["swarm"]
    sc = scene(res)
    per = 4 * sc.block
    path, kept = export_page(res, tmp_path / "page.html", max_bytes=10 * per)
    assert kept == 10
    html = path.read_text()
    assert "<script src" not in html and "<link" not in html  # nothing from a network
    meta = json.loads(re.search(r'id="ds-meta"[^>]*>(.*?)</script>', html, re.S).group(1))
    raw = base64.b64decode(re.search(r'id="ds-frames"[^>]*>(.*?)</script>', html, re.S).group(1))
    got = np.frombuffer(raw, dtype="<f4").reshape(kept, -1)
    keep = np.unique(np.linspace(0, sc.frame_count - 1, 10).round().astype(int))
    assert keep[0] == 0 and keep[-1] == sc.frame_count - 1
    np.testing.assert_array_equal(
        got[:, : 2 * res.n], res.positions[keep].reshape(kept, -1).astype("<f4")
    )
    assert meta["times"] == res.times[keep].tolist() and meta["decimated_from"] == sc.frame_count
    assert len(raw) <= 10 * per
    assert not list(tmp_path.glob(".*"))  # written atomically: no temporary left
    (tmp_path / "probe").write_text("")
    assert path.stat().st_mode == (tmp_path / "probe").stat().st_mode  # the umask's mode
    with pytest.raises(ParameterError, match=r"must be \.html, got 'page\.png'"):
        export_page(res, tmp_path / "page.png")
    with pytest.raises(ParameterError, match=r"max_bytes must be at least one frame"):
        export_page(res, tmp_path / "page.html", max_bytes=10)


def test_summary_only_large_run_says_what_is_missing(tmp_path):
    import dataclasses

    from distswarm.sim.large import simulate_large, uniform_start

    res = simulate_large(
        ds.Aggregation(r=1.0, s=1.2), uniform_start(500, s=1.2, rng=0), dt=0.05, steps=5
    )
    bare = dataclasses.replace(
        res, positions=np.zeros((0, 500, 2)), position_steps=np.zeros(0, dtype=int)
    )
    meta = scene(ds.load(bare.save(tmp_path / "bare.nc"))).meta()
    assert meta["frames"] == 0 and "kept no positions" in meta["missing"]
    assert meta["metrics"]["potential"]["y"] == pytest.approx(res.metrics["potential"].tolist())


@pytest.fixture
def server(folder):
    s = serve(folder, port=0)
    threading.Thread(target=s.serve_forever, daemon=True).start()
    yield s
    s.shutdown()
    s.server_close()


def _get(url):
    try:
        with urllib.request.urlopen(url) as r:
            return r.status, r.read(), r.headers.get("Content-Type")
    except urllib.error.HTTPError as exc:
        return exc.code, exc.read(), exc.headers.get("Content-Type")


def test_server_binds_to_loopback_and_serves_the_page_and_the_data(server, runs):
    assert server.server_address[0] == "127.0.0.1"
    status, body, ctype = _get(server.url)
    assert status == 200 and ctype.startswith("text/html")
    assert b"distswarmViewer" in body and b"<script src" not in body
    status, body, _ = _get(server.url + "api/meta?file=swarm.nc")
    meta = json.loads(body)
    assert status == 200 and meta["frames"] == len(runs["swarm"].times)
    status, body, ctype = _get(server.url + "api/frames?file=swarm.nc&start=2&count=3")
    assert status == 200 and ctype == "application/octet-stream"
    got = np.frombuffer(body, dtype="<f4").reshape(3, -1)[:, : 2 * runs["swarm"].n]
    np.testing.assert_array_equal(got, runs["swarm"].positions[2:5].reshape(3, -1).astype("<f4"))


@pytest.mark.parametrize(
    "rel",
    ["../swarm.nc", "/etc/passwd", "%2e%2e%2fswarm.nc", "notes.txt", "", "sub/../swarm.nc"],
)
def test_server_refuses_a_path_it_was_not_given(server, rel):
    for api in ("meta", "frames"):
        status, body, _ = _get(server.url + f"api/{api}?file={rel}")
        assert status == 403, (rel, api)
        assert "not a file this viewer was given" in json.loads(body)["error"]


def test_server_says_what_is_wrong(server):
    status, body, _ = _get(server.url + "api/meta?file=truncated.nc")
    assert status == 422 and "is not a netCDF-4 run file" in json.loads(body)["error"]
    status, body, _ = _get(server.url + "api/frames?file=swarm.nc&start=100000&count=1")
    assert status == 422 and "the run has" in json.loads(body)["error"]
    status, body, _ = _get(server.url + "api/frames?file=swarm.nc&start=x")
    assert status == 422
    status, body, _ = _get(server.url + "nothing/here")
    assert status == 404 and "no such page" in json.loads(body)["error"]


def test_a_busy_port_moves_to_the_next_and_says_so(folder, monkeypatch):
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        said = []
        s = serve(folder, port=port, say=said.append)
        try:
            assert s.server_address[1] != port
            assert said == [f"port {port} is in use: serving on {s.server_address[1]}"]
        finally:
            s.server_close()
        monkeypatch.setattr(srv_mod, "PORT_TRIES", 1)
        with pytest.raises(ParameterError, match=rf"ports {port}-{port} on 127.0.0.1 are all"):
            serve(folder, port=port)
    with pytest.raises(ParameterError, match=r"port must be in \[0, 65535\], got port=70000"):
        serve(folder, port=70000)


def _cli(*args):
    return subprocess.run(
        [sys.executable, "-m", "distswarm", "view", *map(str, args)],
        capture_output=True,
        text=True,
        timeout=120,
    )


def test_cli_errors_are_one_clear_line(folder, tmp_path):
    out = _cli(folder / "notes.txt", "--no-browser")
    assert out.returncode == 2 and "is not a netCDF-4 run file" in out.stderr
    assert "Traceback" not in out.stderr
    out = _cli(tmp_path / "nothing.nc", "--no-browser")
    assert out.returncode == 2 and "no such file or folder" in out.stderr
    out = _cli(tmp_path, "--no-browser")
    assert out.returncode == 2 and "holds no run file" in out.stderr
    out = _cli(folder / "swarm.nc", "--export", tmp_path / "page.png")
    assert out.returncode == 2 and "must be .html" in out.stderr
    out = _cli(folder, "--export", tmp_path / "page.html")
    assert out.returncode == 2 and "give a run file, not a folder" in out.stderr


def test_cli_exports_and_serves(folder, tmp_path):
    out = _cli(folder / "vicsek.nc", "--export", tmp_path / "page.html")
    assert out.returncode == 0, out.stderr
    assert "wrote" in out.stdout and (tmp_path / "page.html").stat().st_size > 50_000
    proc = subprocess.Popen(
        [sys.executable, "-m", "distswarm", "view", str(folder), "--no-browser", "--port", "0"],
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        line = proc.stdout.readline()
        url = re.search(r"http://127\.0\.0\.1:\d+/", line).group(0)
        assert "run files" in line
        status, body, _ = _get(url + "api/files")
        assert status == 200 and "vicsek.nc" in json.loads(body)["files"]
    finally:
        proc.terminate()
        proc.wait(timeout=30)


def test_page_json_cannot_close_its_script_or_carry_nan():
    text = json_for_script({"m": "</script><!--<script>&", "x": float("nan"), "y": [np.inf]})
    assert "<" not in text and ">" not in text and "&" not in text and "NaN" not in text
    assert json.loads(text) == {"m": "</script><!--<script>&", "x": None, "y": [None]}


def _strict_json(text):
    def bad(name):
        raise ValueError(f"{name} is not JSON")

    return json.loads(text, parse_constant=bad)


def test_export_of_a_run_with_nan_holds_valid_json_and_one_frame_fits(runs, tmp_path):
    import dataclasses

    res = runs["unicycle"]
    poses = res.poses.copy()
    poses[10, 1] = np.nan  # a state the page must survive
    bad = dataclasses.replace(res, poses=poses)
    html = export_page(bad, tmp_path / "nan.html")[0].read_text()
    meta = _strict_json(re.search(r'id="ds-meta"[^>]*>(.*?)</script>', html, re.S).group(1))
    assert meta["trails"][10][1] == [None, None]
    sc = scene(res)
    path, kept = export_page(res, tmp_path / "one.html", max_bytes=4 * sc.block)
    raw = re.search(r'id="ds-frames"[^>]*>(.*?)</script>', path.read_text(), re.S).group(1)
    assert kept == 1 and len(base64.b64decode(raw)) == 4 * sc.block


def test_server_answers_only_requests_for_loopback(server):
    req = urllib.request.Request(server.url + "api/files", headers={"Host": "evil.example:80"})
    try:
        urllib.request.urlopen(req)
        raise AssertionError("served a request for another host")
    except urllib.error.HTTPError as exc:
        assert exc.code == 403 and "127.0.0.1 or localhost only" in json.loads(exc.read())["error"]
    port = server.server_address[1]
    for host in (f"localhost:{port}", f"127.0.0.1:{port}"):
        req = urllib.request.Request(server.url + "api/files", headers={"Host": host})
        assert urllib.request.urlopen(req).status == 200


def test_ipv6_loopback_serves_too(folder):
    s = serve(folder, host="::1", port=0)
    threading.Thread(target=s.serve_forever, daemon=True).start()
    try:
        assert s.url.startswith("http://[::1]:")
        status, body, _ = _get(s.url + "api/files")
        assert status == 200 and "swarm.nc" in json.loads(body)["files"]
    finally:
        s.shutdown()
        s.server_close()


def test_a_link_out_of_the_folder_is_not_offered(folder, tmp_path):
    from distswarm.viz.server import run_files

    d = tmp_path / "d"
    d.mkdir()
    (d / "inside.nc").write_bytes((folder / "swarm.nc").read_bytes())
    (d / "out.nc").symlink_to(folder / "vicsek.nc")
    (d / "in.nc").symlink_to(d / "inside.nc")
    assert run_files(d)[1] == ["in.nc", "inside.nc"]


def test_cli_max_mb_is_checked(folder, tmp_path):
    for bad, msg in (("nan", "max-mb must be finite"), ("-1", "max-mb must be > 0")):
        out = _cli(folder / "swarm.nc", "--export", tmp_path / "p.html", "--max-mb", bad)
        assert out.returncode == 2 and msg in out.stderr and "Traceback" not in out.stderr
