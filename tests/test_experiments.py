"""Monte Carlo sweeps: specs, seeds, the store, serial / LocalCluster / scheduler modes."""

import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import distswarm as ds
from distswarm.experiments import (
    ResultStore,
    SweepSpec,
    execute_task,
    load_spec,
    resume,
    study_spec,
    summarize,
    sweep,
    task_seed,
)
from distswarm.experiments.tasks import TASKS

SMALL = dict(
    task="aggregation",
    grid={"s_over_r": [1.2, 1.5], "n": [6, 8]},
    replicas=3,
    seed=11,
    fixed={"t_final": 60.0},
)


def spec_file(tmp_path, d, name="spec.toml"):
    lines = [f'task = "{d["task"]}"', f"replicas = {d['replicas']}", f"seed = {d['seed']}"]
    for section in ("fixed", "grid"):
        if d.get(section):
            lines.append(f"[{section}]")
            lines += [f"{k} = {json.dumps(v)}" for k, v in d[section].items()]
    p = tmp_path / name
    p.write_text("\n".join(lines) + "\n")
    return p


def cli(*args, **kw):
    return subprocess.Popen(
        [sys.executable, "-m", "distswarm", *map(str, args)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        **kw,
    )


@pytest.fixture(scope="module")
def serial_small(tmp_path_factory):
    out = tmp_path_factory.mktemp("serial")
    return sweep(SweepSpec(**SMALL), out, mode="serial").table


# -- specs and seeds -------------------------------------------------------------


def test_spec_expansion_and_table(serial_small):
    spec = SweepSpec(**SMALL)
    tasks = spec.tasks()
    assert len(tasks) == 12 == len(serial_small)
    assert [t.params["s_over_r"] for t in tasks[::3]] == [1.2, 1.2, 1.5, 1.5]
    assert [t.params["n"] for t in tasks[::3]] == [6, 8, 6, 8]
    assert all(t.params["t_final"] == 60.0 and t.params["method"] == "continuous" for t in tasks)
    assert list(serial_small["task_id"]) == [t.task_id for t in tasks]
    assert list(serial_small["seed"]) == [t.seed for t in tasks]
    assert serial_small["task_id"].is_unique
    assert set(serial_small["status"]) <= {"converged", "final_time"}


def test_explicit_points_are_appended():
    spec = SweepSpec(
        task="aggregation", grid={"n": [6, 7]}, points=[{"n": 9, "s_over_r": 1.4}], replicas=1
    )
    pts = spec.grid_points()
    assert pts == [{"n": 6}, {"n": 7}, {"n": 9, "s_over_r": 1.4}]
    assert spec.swept == ["n", "s_over_r"]
    assert spec.tasks()[2].params["s_over_r"] == 1.4 and spec.tasks()[0].params["s_over_r"] == 1.2


def test_seeds_follow_seedsequence_spawn():
    # SeedSequence(root, spawn_key=(a, b)) is what SeedSequence(root).spawn yields at a, then b
    root = np.random.SeedSequence(7)
    child = root.spawn(3)[2].spawn(5)[4]
    np.testing.assert_array_equal(
        np.random.SeedSequence(7, spawn_key=(2, 4)).generate_state(4), child.generate_state(4)
    )
    expected = int(child.generate_state(1, np.uint64)[0] >> np.uint64(1))
    assert task_seed(7, 2, 4) == expected


def test_adding_replicas_or_points_keeps_existing_seeds():
    base = SweepSpec(**SMALL)
    more = SweepSpec(
        **{**SMALL, "replicas": 5, "grid": {"s_over_r": [1.1, 1.2, 1.5], "n": [6, 8, 10]}}
    )
    old = {t.task_id: t.seed for t in base.tasks()}
    new = {t.task_id: t.seed for t in more.tasks()}
    assert old.items() <= new.items()
    assert len(set(new.values())) == len(new)  # all distinct
    other_root = SweepSpec(**{**SMALL, "seed": 12})
    assert not set(old.values()) & {t.seed for t in other_root.tasks()}


def test_task_replays_from_its_seed(serial_small, capsys, tmp_path):
    """A sweep row replays, from its seed and the task defaults (the dataclass's), both with
    ``simulate`` and with ``distswarm run aggregation``; the replay's file loads with the
    row's parameters and re-checks and redraws as at run time."""
    import json

    from distswarm.cli import main

    row = serial_small.iloc[4]
    defaults = ds.AggregationParams()
    x0 = ds.random_connected(
        int(row["n"]), r=1.0, s=float(row["s_over_r"]), rng=np.random.default_rng(int(row["seed"]))
    )
    res = ds.simulate(
        ds.Aggregation(r=1.0, s=float(row["s_over_r"])),
        x0,
        t_final=60.0,
        dt=defaults.dt,
        tol=defaults.tol,
    )
    assert res.final_edges.shape[0] == row["edges"]
    assert res.potential[-1] == pytest.approx(row["final_potential"], rel=1e-12, abs=1e-15)
    assert bool(res.connected.all()) == row["connected_kept"]
    argv = ["run", "aggregation", "--seed", str(int(row["seed"])), "--n", str(int(row["n"]))]
    argv += ["--s-over-r", str(float(row["s_over_r"])), "--t-final", "60", "--json"]
    main([*argv, "--out", str(tmp_path / "replay")])
    summary = json.loads(capsys.readouterr().out)
    m = summary["metrics"]
    assert m["final_potential"] == pytest.approx(row["final_potential"], rel=1e-12, abs=1e-15)
    assert m["edges"] == row["edges"] and m["min_distance"] == pytest.approx(row["min_distance"])
    run = tmp_path / "replay" / "run.nc"
    replay = ds.load(run)
    assert replay.params == ds.AggregationParams(
        n=int(row["n"]), s_over_r=float(row["s_over_r"]), t_final=60.0
    )
    assert replay.seed == int(row["seed"])
    main(["check", str(run), "--json"])
    assert json.loads(capsys.readouterr().out)["claims"] == summary["claims"]
    main(["plot", str(run), "--out", str(tmp_path / "re.png")])
    import matplotlib.image

    np.testing.assert_array_equal(
        matplotlib.image.imread(tmp_path / "replay" / "run.png"),
        matplotlib.image.imread(tmp_path / "re.png"),
    )


@pytest.mark.parametrize(
    "d, match",
    [
        (
            dict(task="aggregation", grid={"sover": [1.2]}),
            r"unknown parameter\(s\) sover for task 'aggregation'; valid: n, r, s_over_r",
        ),
        (dict(task="swarmalator"), r"unknown task 'swarmalator'; known: aggregation"),
        (dict(task="aggregation", grid={"n": []}), r"grid.n must be a non-empty list"),
        (dict(task="aggregation", grid={"n": 6}), r"grid.n must be a non-empty list, got n=6"),
        (dict(task="aggregation"), r"empty grid"),
        (dict(task="aggregation", grid={"n": ["six"]}), r"n must be int, got n='six'"),
        (
            dict(task="aggregation", grid={"n": [6]}, replicas=0),
            r"replicas must be an integer >= 1",
        ),
        (dict(task="aggregation", grid={"n": [6, 6]}), r"appears twice"),
        (dict(task="aggregation", grid={"n": [6]}, fixed={"n": 7}), r"both in grid and fixed"),
    ],
)
def test_spec_bad_input(d, match):
    with pytest.raises(ds.ParameterError, match=match):
        SweepSpec(**d)


def test_spec_file_unknown_top_key(tmp_path):
    p = tmp_path / "s.toml"
    p.write_text('task = "aggregation"\nreplica = 3\n[grid]\nn = [6]\n')
    with pytest.raises(ds.ParameterError, match=r"unknown key\(s\) replica; known: .*replicas"):
        load_spec(p)


def test_builtin_study_spec():
    spec = study_spec("aggregation")
    assert spec.replicas >= 200
    assert spec.grid["n"] == [6, 12, 25, 50, 100]
    assert min(spec.grid["s_over_r"]) == 1.1 and max(spec.grid["s_over_r"]) == 1.6


# -- the store -------------------------------------------------------------------


def test_task_error_is_recorded_and_sweep_goes_on(tmp_path):
    spec = SweepSpec(task="aggregation", grid={"method": ["discrete", "rk4"]}, replicas=2)
    out = sweep(spec, tmp_path / "e", mode="serial")
    t = out.table
    assert out.failed == 2 and len(t) == 4
    bad = t[t["method"] == "rk4"]
    assert (bad["status"] == "error").all()
    assert bad["error"].str.contains("ParameterError: method must be one of").all()
    assert bad["seed"].notna().all() and bad["edges"].isna().all()
    assert (t[t["method"] == "discrete"]["status"] != "error").all()


def test_folder_with_another_spec_is_refused(tmp_path, serial_small):
    sweep(SweepSpec(**SMALL), tmp_path / "a", mode="serial")
    with pytest.raises(ds.ParameterError, match="holds results of a different spec"):
        sweep(SweepSpec(**{**SMALL, "replicas": 4}), tmp_path / "a", mode="serial")


def test_duplicate_rows_are_dropped_and_order_restored(tmp_path, serial_small):
    spec = SweepSpec(**SMALL)
    store = ResultStore(tmp_path / "d", spec)
    rows = serial_small.to_dict("records")
    store.write_part(rows[6:][::-1])
    store.write_part(rows[:8])  # rows 6, 7 twice
    (store.parts / ".part-x.parquet.tmp").write_bytes(b"half-written")  # ignored
    table = store.finalize()
    pd.testing.assert_frame_equal(table, serial_small)


def test_keyboard_interrupt_then_resume(tmp_path, serial_small):
    spec = SweepSpec(**SMALL)
    calls = []

    def progress(done, failed, total):
        calls.append(done)
        if len(calls) == 5:
            raise KeyboardInterrupt

    first = sweep(spec, tmp_path / "k", mode="serial", batch_size=100, progress=progress)
    assert first.interrupted and first.table is None and first.ran == 5
    assert len(ResultStore(tmp_path / "k", spec).done_ids()) == 5  # flushed on the way out
    second = resume(tmp_path / "k", mode="serial")
    assert second.skipped == 5 and second.ran == 7
    pd.testing.assert_frame_equal(second.table, serial_small)
    log = json.loads((tmp_path / "k" / "sweep.json").read_text())
    assert [e["interrupted"] for e in log] == [True, False]


GATE = Path(__file__).with_name("_gate.py")


def _wait_for(what: str, cond, proc, state, timeout=120.0):
    """Wait for ``cond()`` to hold; fail loudly if ``proc`` ends first or time runs out.

    ``state()`` describes what there is, for the message.
    """
    t0 = time.monotonic()
    while not cond():
        if proc.poll() is not None:
            raise AssertionError(f"ended before {what} ({state()}): {proc.communicate()}")
        if time.monotonic() - t0 > timeout:
            proc.kill()
            raise AssertionError(
                f"not {what} within {timeout:g} s ({state()}): {proc.communicate()}"
            )
        time.sleep(0.02)


def _parts(folder: Path) -> int:
    return len(list((folder / "parts").glob("part-*.parquet")))


def _held(gate: Path) -> list[int]:
    """The pids of processes holding a task at the gate (see tests/_gate.py)."""
    return [int(p.name.split("-")[1]) for p in gate.glob("held-*")]


def _gate_env(gate: Path, hold_after: int) -> dict:
    gate.mkdir()
    return {
        **os.environ,
        "DISTSWARM_TEST_GATE": str(gate),
        "DISTSWARM_TEST_HOLD_AFTER": str(hold_after),
    }


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGINT])
def test_killed_client_then_resume(tmp_path, serial_small, sig):
    # The sweep runs 3 tasks, then holds the 4th at a gate the test never opens:
    # the signal arrives while 9 of 12 tasks remain, on every machine and load.
    spec = spec_file(tmp_path, SMALL)
    out, gate = tmp_path / "run", tmp_path / "gate"
    proc = subprocess.Popen(
        [sys.executable, GATE, "sweep", spec, "--out", out, "--serial", "--batch-size", "1"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=_gate_env(gate, 3),
    )
    _wait_for(
        "3 parts and a held task",
        lambda: _parts(out) == 3 and _held(gate),
        proc,
        lambda: f"{_parts(out)} parts, held by {_held(gate)}",
    )
    proc.send_signal(sig)
    stdout, _ = proc.communicate(timeout=60)
    if sig == signal.SIGINT:
        assert proc.returncode == 130
        assert "interrupted after 3 tasks" in stdout
    else:
        assert proc.returncode == -signal.SIGKILL
    assert len(ResultStore.open(out).done_ids()) == 3
    proc = cli("sweep", "--resume", out, "--serial")
    stdout, stderr = proc.communicate(timeout=300)
    assert proc.returncode == 0, stderr
    assert "3 already done, 9 run now" in stdout
    table = pd.read_parquet(out / "results.parquet").astype(serial_small.dtypes.to_dict())
    assert table["task_id"].is_unique and len(table) == len(serial_small)
    pd.testing.assert_frame_equal(table, serial_small)


# -- Dask ------------------------------------------------------------------------


@pytest.mark.slow
def test_local_cluster_equals_serial(tmp_path, serial_small):
    out = sweep(SweepSpec(**SMALL), tmp_path / "local", mode="local", workers=2, batch_size=4)
    assert out.ran == 12 and out.failed == 0
    pd.testing.assert_frame_equal(out.table, serial_small)
    assert json.loads((tmp_path / "local" / "sweep.json").read_text())[0]["workers"] == 2


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _dask_cluster(env=None, preload=None):
    """A real `dask scheduler` and two `dask worker` processes (no nanny) on 127.0.0.1."""
    from dask.distributed import Client

    port = _free_port()
    addr = f"tcp://127.0.0.1:{port}"
    env = {**(env or os.environ), "DASK_DISTRIBUTED__WORKER__DAEMON": "False"}
    quiet = dict(stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
    scheduler = [sys.executable, "-m", "distributed.cli.dask_scheduler"]
    worker = [sys.executable, "-m", "distributed.cli.dask_worker", addr, "--nthreads", "1"]
    worker += ["--no-nanny", "--no-dashboard", "--host", "127.0.0.1"]
    if preload is not None:
        worker += ["--preload", str(preload)]
    procs = [
        subprocess.Popen(
            [*scheduler, "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"], **quiet
        )
    ]
    try:
        workers = [subprocess.Popen(worker, **quiet) for _ in range(2)]
        procs += workers
        with Client(addr, timeout=30) as c:
            c.wait_for_workers(2, timeout=60)
        yield addr, workers
    finally:
        for p in procs:
            p.kill()
            p.wait()


@pytest.fixture
def dask_cluster():
    yield from _dask_cluster()


@pytest.fixture
def gated_dask_cluster(tmp_path):
    """Two workers that each run 2 tasks, then hold the next at tmp_path/gate."""
    gate = tmp_path / "gate"
    env = {**_gate_env(gate, 2), "NUMBA_NUM_THREADS": "2", "OPENBLAS_NUM_THREADS": "2"}
    yield from ((addr, workers, gate) for addr, workers in _dask_cluster(env, preload=GATE))


@pytest.mark.slow
def test_scheduler_mode_survives_a_killed_worker(tmp_path, serial_small, gated_dask_cluster):
    # Each worker holds its third task at the gate; the first worker is killed
    # while it holds one, so a task in flight is lost and must be run again.
    addr, workers, gate = gated_dask_cluster
    out = tmp_path / "sched"
    proc = cli(
        "sweep", spec_file(tmp_path, SMALL), "--out", out, "--scheduler", addr, "--batch-size", 1
    )
    pids = {w.pid for w in workers}
    _wait_for(
        "4 parts and a task held by each worker",
        lambda: _parts(out) == 4 and set(_held(gate)) == pids,
        proc,
        lambda: f"{_parts(out)} parts, held by {_held(gate)}, workers {sorted(pids)}",
    )
    # the tasks run their kernels and BLAS with one thread (threads_per_worker=1), though
    # each worker started two of each
    assert {p.read_text() for p in gate.glob("held-*")} == {"1 1"}
    workers[0].kill()
    workers[0].wait()
    (gate / "release").touch()
    stdout, stderr = proc.communicate(timeout=300)
    assert proc.returncode == 0, stderr
    assert "12 tasks: 0 already done, 12 run now (0 failed)" in stdout and "[scheduler]" in stdout
    assert workers[1].poll() is None
    table = pd.read_parquet(out / "results.parquet").astype(serial_small.dtypes.to_dict())
    assert table["task_id"].is_unique and len(table) == len(serial_small)  # each task once
    pd.testing.assert_frame_equal(table, serial_small)  # row for row


@pytest.mark.slow
def test_scheduler_mode_equals_serial(tmp_path, serial_small, dask_cluster):
    addr, _ = dask_cluster
    out = sweep(SweepSpec(**SMALL), tmp_path / "s2", scheduler=addr)
    pd.testing.assert_frame_equal(out.table, serial_small)


def test_unreachable_scheduler_fails_fast(tmp_path):
    port = _free_port()
    t0 = time.time()
    with pytest.raises(ds.DistswarmError, match=f"tcp://127.0.0.1:{port}"):
        sweep(
            SweepSpec(**SMALL),
            tmp_path / "u",
            scheduler=f"tcp://127.0.0.1:{port}",
            connect_timeout=1.0,
        )
    assert time.time() - t0 < 30


def test_cli_sweep_errors(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('task = "aggregation"\n[grid]\nsover = [1.2]\n')
    proc = cli("sweep", bad, "--out", tmp_path / "o")
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 2 and "valid: n, r, s_over_r" in err and "Traceback" not in err
    proc = cli("sweep", "--resume", tmp_path / "nothing")
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 2 and "not a sweep folder" in err
    good = spec_file(tmp_path, SMALL)
    proc = cli("sweep", good, "--out", tmp_path / "t", "--threads-per-worker", 0)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 2 and "threads_per_worker must be >= 1" in err
    assert not (tmp_path / "t" / "parts").exists()  # refused before anything ran


@pytest.mark.slow
def test_cli_sweep_writes_summary_and_figure(tmp_path, serial_small):
    out = tmp_path / "c"
    proc = cli("sweep", spec_file(tmp_path, SMALL), "--out", out, "--serial", "--csv")
    _, stderr = proc.communicate(timeout=300)
    assert proc.returncode == 0, stderr
    csv = pd.read_csv(out / "results.csv")
    assert list(csv["task_id"]) == list(serial_small["task_id"])
    summary = pd.read_csv(out / "summary.csv")
    assert len(summary) == 4 and (out / "summary.png").stat().st_size > 1000


# -- analysis --------------------------------------------------------------------


def test_summarize_against_hand_computation(serial_small):
    s = summarize(serial_small, ["s_over_r", "n"], TASKS["aggregation"].schema)
    assert len(s) == 4 and (s["tasks"] == 3).all() and (s["errors"] == 0).all()
    for _, row in s.iterrows():
        grp = serial_small[
            (serial_small["s_over_r"] == row["s_over_r"]) & (serial_small["n"] == row["n"])
        ]
        pot = grp["final_potential"].to_numpy(dtype=float)
        assert row["final_potential_mean"] == pytest.approx(pot.mean())
        assert row["final_potential_std"] == pytest.approx(pot.std(ddof=1))
        assert row["final_potential_median"] == pytest.approx(np.median(pot))
        assert row["connected_kept_frac"] == pytest.approx(
            grp["connected_kept"].astype(float).mean()
        )


def test_execute_task_is_pure():
    spec = SweepSpec(**SMALL)
    t = spec.tasks()[3]
    assert execute_task("aggregation", t, spec.swept) == execute_task("aggregation", t, spec.swept)


def test_resume_is_refused_when_the_task_defaults_changed(tmp_path):
    """spec.json records the defaults the spec left open; a folder whose recorded
    defaults differ from the current ones is not resumed (its rows would mix)."""
    import json

    spec = SweepSpec(task="aggregation", grid={"n": [4]}, replicas=1, fixed={"t_final": 1.0})
    out = tmp_path / "s"
    sweep(spec, out, mode="serial")
    stored = json.loads((out / "spec.json").read_text())
    assert stored["task_defaults"] == TASKS["aggregation"].defaults
    stored["task_defaults"]["tol"] = 1e-5  # as a sweep started before tol's default moved
    (out / "spec.json").write_text(json.dumps(stored))
    with pytest.raises(ds.ParameterError, match=r"tol: 1e-05 then, 1e-06 now"):
        resume(out, mode="serial")
    del stored["task_defaults"]  # a folder from before the defaults were recorded
    (out / "spec.json").write_text(json.dumps(stored))
    with pytest.warns(UserWarning, match="does not record the task defaults"):
        resume(out, mode="serial")
