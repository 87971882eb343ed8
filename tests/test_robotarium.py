"""The laws on the Robotarium (issue 19), against the Robotarium's simulator itself
(``rps``, no mock): its constants, its error counts, its dynamics."""

from __future__ import annotations

import numpy as np
import pytest
import rps.robotarium as robotarium

import distswarm as ds
from distswarm.errors import ParameterError
from distswarm.params import RobotariumAggregationParams as P
from distswarm.params import RobotariumAvoidanceParams as A
from distswarm.params import RobotariumLeaderParams as L
from distswarm.robotarium import ARENA, experiment_config, run_robotarium, saturate
from distswarm.robotarium import experiment as experiment_mod


def test_the_arena_is_the_simulators():
    sim = robotarium.Robotarium(number_of_robots=2, show_figure=False, sim_in_real_time=False)
    assert list(ARENA.bounds) == [
        sim.boundaries[0],
        sim.boundaries[0] + sim.boundaries[2],
        sim.boundaries[1],
        sim.boundaries[1] + sim.boundaries[3],
    ]
    for name in (
        "robot_diameter",
        "wheel_radius",
        "base_length",
        "max_linear_velocity",
        "max_angular_velocity",
        "max_wheel_velocity",
        "time_step",
    ):
        assert getattr(ARENA, name) == pytest.approx(getattr(sim, name), rel=1e-12), name


def test_saturation_keeps_the_direction_and_the_simulators_limits(rng):
    sim = robotarium.Robotarium(number_of_robots=2, show_figure=False, sim_in_real_time=False)
    v = rng.normal(scale=1.0, size=2000)
    w = rng.normal(scale=20.0, size=2000)
    v2, w2, c = saturate(v, w)
    wheels = sim._uni_to_diff(np.vstack([v2, w2]))  # the simulator's own wheel speeds
    assert np.abs(wheels).max() <= sim.max_wheel_velocity * (1 - 0.01) + 1e-12
    assert np.abs(w2).max() <= sim.max_angular_velocity
    np.testing.assert_allclose(v2 * w, w2 * v, atol=1e-12)  # parallel to (v, ω)
    assert ((c > 0) & (c <= 1)).all() and (np.sign(v2) == np.sign(v)).all()
    small = np.array([0.05, -0.1]), np.array([0.5, 1.0])
    out = saturate(*small)
    np.testing.assert_array_equal(out[0], small[0])  # within the limits: untouched
    np.testing.assert_array_equal(out[1], small[1])


def _spied(params, seed: int = 0):
    """Run ``params`` with every get_poses() logged by the simulator class itself: the run
    and (steps + 1, 3, n) of what get_poses returned."""
    seen = []
    orig = robotarium.Robotarium.get_poses

    def spy(self):
        out = orig(self)
        seen.append(out.copy())
        return out

    robotarium.Robotarium.get_poses = spy
    try:
        res = run_robotarium(params, seed=seed)
    finally:
        robotarium.Robotarium.get_poses = orig
    return res, np.array(seen)


@pytest.fixture(scope="module")
def spied():
    return _spied(P(n=8, iterations=400), seed=2)


def test_recorded_positions_are_what_get_poses_returned(spied):
    res, seen = spied
    assert seen.shape == (401, 3, 8)
    np.testing.assert_array_equal(res.positions, seen[:, :2].transpose(0, 2, 1))
    np.testing.assert_allclose(res.times, np.arange(401) * ARENA.time_step)
    # and the simulator moved them as a unicycle at the recorded speeds
    x = seen
    step = x[1:, :2] - x[:-1, :2]
    speed = np.hypot(step[:, 0], step[:, 1]) / ARENA.time_step
    np.testing.assert_allclose(res.max_speed[:-1], speed.max(axis=1), rtol=1e-9, atol=1e-12)


def test_the_run_keeps_the_limits_and_the_aggregation_claims(spied):
    res, _ = spied
    info = res.parameters["robotarium"]
    assert info["errors"] == {"boundary": 0, "collision": 0, "actuator": 0}
    assert info["max_wheel_speed"] <= ARENA.max_wheel_velocity
    assert res.connected.all() and res.min_distance.min() > ARENA.robot_diameter
    assert res.edge_count[-1] >= res.edge_count[0]  # the swarm aggregates


def test_a_too_fast_gain_is_saturated_and_no_actuator_error_is_counted():
    res = run_robotarium(P(n=6, gain=100.0, iterations=150), seed=1)
    info = res.parameters["robotarium"]
    assert info["saturated_steps"] == 150 and info["min_scale"] < 0.05
    assert info["errors"]["actuator"] == 0
    assert info["max_wheel_speed"] <= ARENA.max_wheel_velocity


def test_without_saturation_the_simulator_counts_actuator_errors(monkeypatch):
    """The check can fail: the same run with the saturation removed."""
    monkeypatch.setattr(experiment_mod, "saturate", lambda v, w: (v, w, np.ones_like(v)))
    res = run_robotarium(P(n=6, gain=100.0, iterations=150), seed=1)
    assert res.parameters["robotarium"]["errors"]["actuator"] > 100
    monkeypatch.undo()
    # the simulator keeps its counts in one dict for all instances: the next run is clean
    res = run_robotarium(P(n=6, gain=100.0, iterations=50), seed=1)
    assert res.parameters["robotarium"]["errors"]["actuator"] == 0


def test_the_file_loads_back_and_every_tool_reads_it(spied, tmp_path):
    from distswarm.viz.view import scene

    res, _ = spied
    back = ds.load(res.save(tmp_path / "run.nc"))
    np.testing.assert_array_equal(back.positions, res.positions)
    assert back.parameters["robotarium"]["errors"]["actuator"] == 0
    assert back.behavior().s == pytest.approx(0.45)
    assert scene(back).meta()["frames"] == 401


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        ({"n": 50, "spacing": 0.99, "r": 0.4}, r"50 robots at spacing 0\.594 m need a 9 x 6"),
        ({"r": 0.2}, r"r must exceed the robots' footprint .* = 0\.21 m\), got r=0\.2 m"),
        ({"r": 1.0, "s_over_r": 2.5}, r"s must be below the arena's side \(2 m\), got s=2\.5 m"),
        ({"iterations": 20000}, r"iterations must be at most 18181 \(600 s on the testbed\)"),
        ({"spacing": 0.3}, r"the start's spacing \(spacing x s = 0\.135 m\) must exceed"),
        ({"spacing": 1.0}, r"spacing must be < 1 \(a lattice .*\), got spacing=1"),
    ],
)
def test_bad_input_is_refused_before_the_run(kw, match):
    with pytest.raises(ParameterError, match=match):
        experiment_config(P(**kw))


def _imports(path):
    """The packages a module imports when it is imported (its top-level statements; what
    a function imports when called is left to the fresh-environment run)."""
    import ast

    tree = ast.parse(path.read_text())
    out = set()
    top = [n for n in tree.body if not isinstance(n, ast.FunctionDef | ast.ClassDef)]
    for node in (m for t in top for m in ast.walk(t)):
        if isinstance(node, ast.Import):
            out |= {a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0:
            out.add(node.module.split(".")[0])
    return out


def test_export_writes_main_py_and_copies_of_the_law(tmp_path):
    import json
    import sys

    from distswarm.robotarium.export import export_robotarium

    p = P(n=6, iterations=200)
    files = export_robotarium(p, tmp_path)
    main = tmp_path / "main.py"
    assert main in files and "r.call_at_scripts_end()" in main.read_text()
    assert _imports(main) <= {"json", "os", "pathlib", "numpy", "rps", "distswarm"}
    root = __import__("pathlib").Path(ds.__file__).parent
    third = set()
    for f in (tmp_path / "distswarm").rglob("*.py"):
        # each is this installation's module, byte for byte (not a second copy of the law)
        assert f.read_bytes() == (root / f.relative_to(tmp_path / "distswarm")).read_bytes()
        third |= _imports(f) - set(sys.stdlib_module_names)
    assert third <= {"numpy", "scipy", "rps", "distswarm"}, third
    assert (tmp_path / "distswarm/behaviors/aggregation.py").is_file()
    cfg = json.loads((tmp_path / "experiment.json").read_text())
    assert cfg == experiment_config(p)


def test_cli_runs_and_refuses_with_the_limit(tmp_path):
    import subprocess
    import sys

    def cli(*a):
        return subprocess.run(
            [sys.executable, "-m", "distswarm", "robotarium", *a],
            capture_output=True,
            text=True,
            timeout=300,
        )

    out = cli("run", "aggregation", "--iterations", "120", "--n", "5", "--out", str(tmp_path))
    assert out.returncode == 0, out.stderr
    assert "simulator errors: boundary 0, collision 0, actuator 0" in out.stdout
    assert ds.load(tmp_path / "run.nc").positions.shape == (121, 5, 2)
    out = cli("run", "aggregation", "--r", "0.1")
    assert out.returncode == 2 and "r must exceed the robots' footprint" in out.stderr
    out = cli("export", "aggregation", "--n", "60", "--out", str(tmp_path / "x"))
    assert out.returncode == 2 and "n must be <= 50, got n=60" in out.stderr


def test_a_stubborn_leader_walks_its_waypoints_and_the_swarm_follows():
    """Eq. (5.6): the leader moves at u_ref, here in τ = gain·t. Its steered point (the
    projection ahead of it) follows the reference, which the file records in seconds."""
    from distswarm.sim.metrics import leader_reference

    p = L(n=8, gain=2.0, iterations=900, speed=0.03)
    res = run_robotarium(p, seed=3)
    info = res.parameters["robotarium"]
    assert info["errors"] == {"boundary": 0, "collision": 0, "actuator": 0}
    ell, ref = leader_reference(res)
    # the file's reference: the waypoints walked at speed·gain m/s from t0/gain s
    pts = np.asarray(info["waypoints"]) - info["waypoints"][0]
    t_end = p.t0 / p.gain + np.linalg.norm(np.diff(pts, axis=0), axis=1).sum() / (0.06)
    k = int(np.searchsorted(res.times, t_end)) + 1
    np.testing.assert_allclose(ref[k] - ref[0], pts[-1], atol=1e-9)  # walked the whole path
    k_half = int(np.searchsorted(res.times, p.t0 / p.gain + 0.25 / 0.06))
    leg = (pts[1] - pts[0]) / np.linalg.norm(pts[1] - pts[0])
    walked = 0.06 * (res.times[k_half] - p.t0 / p.gain)  # on the first leg
    np.testing.assert_allclose(ref[k_half] - ref[0], walked * leg, atol=1e-9)
    lead = res.positions[:, ell]
    head = np.array([np.cos(res.poses[:, 2, ell]), np.sin(res.poses[:, 2, ell])]).T
    steered = lead + p.projection * head
    start = steered[0] - ref[0]  # the steered point starts a projection ahead
    lag = np.linalg.norm(steered - (ref + start), axis=1)
    assert lag.max() < 0.02, lag.max()  # it tracks (the unicycle's lag on the corners)
    assert res.connected.all()


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        ({"leader": 12}, r"leader must be in \[0, 9\] for n=10, got leader=12"),
        ({"speed": 0.07, "gain": 2.0}, r"0\.07 x 2 = 0\.14 m/s exceeds 0\.137 m/s, the fastest"),
        (
            {"speed": 0.03, "gain": 2.0, "mode": "feedback"},
            r"x s/\(s - r\) = 3 \(the feedback leader's top\): 0\.03 x 2 x 3 = 0\.18 m/s",
        ),
        ({"waypoints": "0,0;3,0"}, r"the start swept along the waypoints spans x"),
        ({"waypoints": "0,0;a,b"}, r"waypoints must read 'x,y;x,y;\.\.\.'"),
    ],
)
def test_bad_leader_input_is_refused_before_the_run(kw, match):
    with pytest.raises(ParameterError, match=match):
        experiment_config(L(**kw))


def test_avoiding_robots_swap_places_at_constant_speed_and_keep_r_pz():
    """§3.2 on the robots: every robot reaches the opposite point, no pair comes within
    R_pz (checked on the poses by brute force), the simulator counts nothing, and the
    speed is constant (the thesis' avoidance turns only: saturation never scales v)."""
    p = A(n=6, iterations=700)
    res, seen = _spied(p)
    np.testing.assert_array_equal(res.poses, seen.transpose(0, 2, 1))
    info = res.parameters["robotarium"]
    assert info["errors"] == {"boundary": 0, "collision": 0, "actuator": 0}
    d = np.linalg.norm(res.poses[:, :, None, :2] - res.poses[:, None, :, :2], axis=3)
    d[:, np.arange(6), np.arange(6)] = np.inf
    assert d.min() >= p.R_pz and not res.events_of("collision")
    np.testing.assert_allclose(d.min(axis=(1, 2)), res.min_distance)
    goals = np.asarray(info["goals"])
    assert (np.linalg.norm(res.poses[-1, :, :2] - goals, axis=1) < 0.06).all()
    assert len(res.events_of("goal_reached")) == 6
    v = res.speed[:-1]
    assert info["saturated_steps"] == 0 and np.isin(v, [0.0, p.speed]).all()
    assert (np.nan_to_num(res.info["nu"]) > 0).any()  # they did avoid


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        ({"R_pz": 0.1}, r"R_pz must exceed the robots' diameter 0\.11 m, got R_pz=0\.1"),
        ({"speed": 0.25}, r"speed must be below the robots' 0\.2 m/s, got speed=0\.25"),
        ({"radius": 0.95}, r"radius must be at most 0\.89 m .*, got radius=0\.95"),
        ({"n": 20}, r"20 robots on a circle of radius 0\.7 m start 0\.219 m apart"),
    ],
)
def test_bad_avoidance_input_is_refused_before_the_run(kw, match):
    with pytest.raises(ParameterError, match=match):
        experiment_config(A(**kw))


@pytest.mark.slow
def test_the_export_runs_where_only_the_robotariums_packages_are(tmp_path):
    """A fresh virtual environment with NumPy, SciPy, matplotlib, cvxopt and rps only: the
    exported main.py runs, the simulator reports no error, and it ends where the run in
    process ends (the same code)."""
    import os
    import subprocess
    import sys

    from distswarm.robotarium.export import export_robotarium

    env_dir = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(env_dir)], check=True)
    py = env_dir / "bin" / "python"
    pkgs = ["numpy", "scipy", "matplotlib", "cvxopt", "robotarium-python-simulator"]
    subprocess.run([py, "-m", "pip", "install", "--quiet", *pkgs], check=True, timeout=900)
    listed = subprocess.run([py, "-m", "pip", "list"], capture_output=True, text=True).stdout
    assert "distswarm" not in listed and "networkx" not in listed and "numba" not in listed
    from distswarm.params import RobotariumLocalizationParams as Z

    for p in (
        P(n=8, iterations=300),
        L(n=8, iterations=400, gain=2.0),
        A(iterations=500),
        Z(steps=3),
    ):
        sub = tmp_path / p.system
        export_robotarium(p, sub, seed=4)
        end = tmp_path / f"{p.system}.npy"
        env = dict(os.environ, DISTSWARM_HEADLESS="1", DISTSWARM_POSES=str(end))
        env.pop("PYTHONPATH", None)
        out = subprocess.run([py, "main.py"], cwd=sub, env=env, capture_output=True, text=True)
        assert out.returncode == 0, out.stderr
        assert "No errors in your simulation!" in out.stdout
        res = run_robotarium(p, seed=4)
        if p.system == "avoidance":
            last = res.poses[-1]
        elif p.system == "localization":  # (the centres at the last step's end)
            last = res.robots["positions"][-1]
        else:
            last = res.positions[-1]
        np.testing.assert_array_equal(np.load(end).T[:, : last.shape[1]], last)


def _holds(res):
    from distswarm.robotarium.claims import claims

    return {r["claim"].split(" (")[0]: r["holds"] for r in claims(res)}


def test_the_claims_hold_on_the_default_runs_beside_the_ideal_ones():
    from distswarm.robotarium.claims import table

    for p in (P(iterations=900), L(mode="stubborn", iterations=900, gain=2.0)):
        rows = table(run_robotarium(p))
        assert all(r["holds"] for r in rows), rows
        assert all(r["ideal_holds"] in (True, None) for r in rows), rows


def test_each_claim_can_fail(monkeypatch):
    """The mutation that each claim is there to catch."""
    from distswarm.behaviors.aggregation import Aggregation
    from distswarm.behaviors.leader import LeaderFollower

    assert not _holds(run_robotarium(P(iterations=120)))["an equilibrium is reached"]
    import distswarm.robotarium.run as run_mod

    lattice = run_mod.lattice_start
    monkeypatch.setattr(  # a start spread past s, which experiment_config would refuse
        run_mod, "lattice_start", lambda n, spacing, **kw: lattice(n, 1.4 * spacing, **kw)
    )
    assert not _holds(run_robotarium(P(iterations=60)))["the s-disk graph stays connected"]
    monkeypatch.undo()
    orig = Aggregation.agent_control
    monkeypatch.setattr(
        Aggregation, "agent_control", lambda self, rel: orig(self, rel) + np.array([0.05, 0.0])
    )
    assert not _holds(run_robotarium(P(iterations=300)))["the centroid stays put"]
    monkeypatch.undo()
    slow = LeaderFollower.leader_velocity
    monkeypatch.setattr(LeaderFollower, "leader_velocity", lambda self, *a: 0.5 * slow(self, *a))
    assert not _holds(run_robotarium(L(iterations=900, gain=2.0)))[
        "the stubborn leader moves at u_ref"
    ]
    assert not _holds(run_robotarium(L(mode="feedback")))[
        "the feedback leader walks its whole path"
    ]


def test_a_law_that_gives_nan_stops_the_run(monkeypatch):
    """rps's checks are comparisons, which NaN passes: the loop refuses it itself."""
    from distswarm.behaviors.aggregation import Aggregation
    from distswarm.errors import SimulationError

    monkeypatch.setattr(Aggregation, "agent_control", lambda self, rel: np.array([np.nan, 0.0]))
    with pytest.raises(SimulationError, match=r"the law's input is not finite at step 0"):
        run_robotarium(P(iterations=5))


def test_avoidance_claims_catch_a_turn_the_short_way(monkeypatch):
    """The safety bug of issue 14: turning by wrap(β̂ − φe) sweeps through B_ep."""
    import distswarm.avoidance.evader as ev
    from distswarm.geometry import wrap_angle

    p = A(iterations=700, policy="random")  # (the random side makes turns the long way)
    good = _holds(run_robotarium(p))
    assert good["no turn enters B_ep"] and good["Definition 1: every pair keeps R_pz"]
    monkeypatch.setattr(ev, "gap_turn", lambda arcs, phi, target: wrap_angle(target - phi))
    assert not _holds(run_robotarium(p))["no turn enters B_ep"]
    monkeypatch.undo()
    orig = ev.gap_turn
    monkeypatch.setattr(ev, "gap_turn", lambda arcs, phi, target: -orig(arcs, phi, target))
    bad = _holds(run_robotarium(A(iterations=700)))  # turning away from the gap
    assert not bad["no turn enters B_ep"] and not bad["Definition 1: every pair keeps R_pz"]


# -- Ch. 6: self-localization from bumps on the robots -----------------------------------


@pytest.fixture(scope="module")
def localized():
    from distswarm.params import RobotariumLocalizationParams as Z

    return _spied(Z(steps=6), seed=3)


def test_each_step_ends_where_get_poses_said_and_bumps_and_cells_are_recomputed(localized):
    """Positions at each step's end are get_poses() exactly; each robot's bump, true cell
    and chain step are recomputed here by brute force (a loop over pairs, the angle)."""
    import math

    res, seen = localized
    cfg = res.parameters["robotarium"]
    rb, per, n = res.robots, cfg["step_iterations"], cfg["n"]
    assert seen.shape[0] == 6 * per + 1
    np.testing.assert_array_equal(rb["positions"], seen[::per, :2].transpose(0, 2, 1))
    w = np.asarray(cfg["widths"])
    edges = np.concatenate([[0.0], np.cumsum(w)]) / w.sum() * 2 * math.pi
    for k, x in enumerate(rb["positions"]):
        for i in range(n):
            a = math.atan2(x[i, 1], x[i, 0]) % (2 * math.pi)
            assert edges[rb["cells"][k, i]] <= a < edges[rb["cells"][k, i] + 1]
            if k:
                near = [
                    j for j in range(n) if j != i and math.dist(x[i], x[j]) <= cfg["bump_distance"]
                ]
                assert rb["observations"][k - 1, i] == int(bool(near))
    step = (rb["assigned"][1:] - rb["assigned"][:-1]) % 10
    assert set(np.unique(step)) <= {0, 1}  # stay or move one cell on (eq. 6.4's P)
    assert cfg["errors"] == {"boundary": 0, "collision": 0, "actuator": 0}
    assert rb["observations"].any() and not rb["observations"].all()


def test_each_robots_filter_takes_its_own_bumps_only(localized):
    """The beliefs the robots computed in the loop (streaming eq. 6.8) equal the batch
    forward filter on that robot's own bumps; another robot's bumps give other beliefs."""
    from distswarm.localization.hmm import forward_filter
    from distswarm.localization.model import CollisionModel

    res, _ = localized
    cfg, rb = res.parameters["robotarium"], res.robots
    P = np.asarray(cfg["transition"])
    G = CollisionModel(
        P, cfg["areas"], agents=cfg["n"], collision_area=np.pi * cfg["bump_distance"] ** 2
    ).emission(6)
    prior = np.eye(10)[cfg["start_cells"]]
    for i in range(cfg["n"]):
        mine = forward_filter(P, G, rb["observations"][:, i], prior[i])
        np.testing.assert_allclose(rb["beliefs"][:, i], mine, atol=1e-12)
    other = [
        i
        for i in range(1, cfg["n"])
        if (rb["observations"][:, i] != rb["observations"][:, 0]).any()
    ]
    assert other, "some robot's bumps differ from robot 0's"
    wrong = forward_filter(P, G, rb["observations"][:, other[0]], prior[0])
    assert not np.allclose(rb["beliefs"][:, 0], wrong)
    np.testing.assert_array_equal(res.beliefs, rb["beliefs"][:, 0])  # the file's robot 0


def test_the_localization_file_loads_back_and_every_tool_reads_it(localized, tmp_path):
    import xarray as xr

    from distswarm.viz.animate import animate
    from distswarm.viz.view import scene

    res, _ = localized
    back = ds.load(res.save(tmp_path / "run.nc"))
    for key, value in res.robots.items():
        np.testing.assert_array_equal(back.robots[key], value)
    with xr.open_dataset(tmp_path / "run.nc") as d:
        assert d["robot_observations"].shape == (6, 8)
    assert scene(back).meta()["frames"] == 6
    animate(back, tmp_path / "a.gif")
    assert (tmp_path / "a.gif").stat().st_size > 0
    from distswarm.viz.localization import plot_localization

    plot_localization(back)
    import subprocess
    import sys

    out = subprocess.run(
        [sys.executable, "-m", "distswarm", "check", str(tmp_path / "run.nc")],
        capture_output=True,
        text=True,
        timeout=300,
    )  # `check` gives the Robotarium's own claims, over every robot's filter
    assert "the PMAP estimate from bumps beats the prior alone" in out.stdout, out.stderr
    assert "the robots keep to the chain" in out.stdout


@pytest.mark.parametrize(
    "kw, match",
    [
        ({"n": 50}, r"50 robots do not fit on the ring 0.2 m apart"),
        ({"thickness": 0.2}, r"thickness must be at least 0.24 m .* got thickness=0.2"),
        ({"radius": 0.8}, r"outer radius .* = 1.05 m must be at most 0.89 m"),
        ({"bump_distance": 0.1}, r"bump_distance must exceed the robots' diameter 0.11 m"),
        (
            {"step_iterations": 10},
            r"step_iterations must be at least 337 .* got step_iterations=10",
        ),
        ({"epsilon": 0.1}, r"epsilon must be <= min\(widths\) = 0.09"),
        ({"steps": 51}, r"steps x step_iterations must be at most 18181 .* got 51 x 360 = 18360"),
        ({"gain": 0.01}, r"step_iterations must be at least 3337 .* 1 / gain = 100 s"),
        ({"bump_distance": 0.3}, r"bump_distance must be at most thickness / 2 = 0.25 m"),
        (
            {"radius": 0.3, "thickness": 0.4, "bump_distance": 0.2},
            r"bump_distance must be below the hole's diameter .* = 0.2 m",
        ),
    ],
)
def test_bad_localization_input_is_refused_before_the_run(kw, match):
    from distswarm.params import RobotariumLocalizationParams as Z

    with pytest.raises(ParameterError, match=match):
        experiment_config(Z(**kw))


def test_the_ideal_run_is_the_microscopic_simulation_and_the_claims_can_fail(
    localized, monkeypatch
):
    """The ideal run's robot 0 is simulate_microscopic's own robot 0; each localization
    claim fails on the mutation it is there to catch."""
    from distswarm.localization.localizer import CollisionLocalizer
    from distswarm.localization.model import CircularTrack, simulate_microscopic
    from distswarm.params import RobotariumLocalizationParams as Z
    from distswarm.robotarium.arena import Ring
    from distswarm.robotarium.claims import ideal_run

    res, _ = localized
    cfg = res.parameters["robotarium"]
    ideal = ideal_run(res)
    ring = Ring(cfg["widths"], cfg["radius"], cfg["thickness"])
    mic = simulate_microscopic(
        CircularTrack(tuple(ring.lengths), cfg["thickness"]),
        np.asarray(cfg["transition"]),
        agents=8,
        robot_radius=0.5 * cfg["bump_distance"],
        steps=6,
        rng=res.seed,
        cells0=cfg["start_cells"],
    )
    np.testing.assert_array_equal(ideal.observations, mic.observations)
    np.testing.assert_array_equal(ideal.cells, mic.cells[:, 0])
    np.testing.assert_array_equal(ideal.robots["cells"][0], cfg["start_cells"])
    assert "the robots keep to the chain" not in _holds(ideal)  # (true by construction)

    # a filter that ignores its bumps is no better than the prior alone
    def blind(self, bump):
        self.filter.belief = self.filter.predict()
        return self.filter.belief.copy(), int(np.argmax(self.filter.belief))

    monkeypatch.setattr(CollisionLocalizer, "step", blind)
    blind_run = run_robotarium(Z(steps=4), seed=3)
    assert not _holds(blind_run)["the PMAP estimate from bumps beats the prior alone"]
    monkeypatch.undo()
    # a bump at every step is far more than eqs. (6.1)-(6.2) expect
    import dataclasses

    always = dict(res.robots, observations=np.ones_like(res.robots["observations"]))
    assert not _holds(dataclasses.replace(res, robots=always))[
        "the mean-field model predicts the bump rate"
    ]
    # steps too short to reach the next cell (past experiment_config's own check)
    import distswarm.robotarium.run as run_mod

    check = run_mod._localization_config
    monkeypatch.setattr(
        run_mod,
        "_localization_config",
        lambda p, seed: dict(check(p, seed), step_iterations=40, iterations=40 * p.steps),
    )
    assert not _holds(run_robotarium(Z(steps=12), seed=3))["the robots keep to the chain"]
