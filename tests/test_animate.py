"""Animations of every run kind (issue 17, item 1), read back with imageio."""

from __future__ import annotations

import subprocess
import sys

import imageio.v3 as iio
import imageio_ffmpeg
import numpy as np
import pytest

import distswarm as ds
from distswarm.errors import ParameterError
from distswarm.viz.animate import animate, frame_count, frame_indices


def _runs():
    from distswarm.params import (
        EncounterParams,
        FlockingParams,
        GuidanceParams,
        LocalizationParams,
        TrackGuidanceParams,
        VicsekParams,
    )
    from distswarm.sim.baselines import run_flocking, run_guidance, run_track_guidance, run_vicsek
    from distswarm.sim.encounters import run_encounter
    from distswarm.sim.large import simulate_large, uniform_start
    from distswarm.sim.localization import run_localization
    from distswarm.sim.navigation import run_navigation

    x0 = ds.random_connected(8, r=1.0, s=1.2, rng=np.random.default_rng(0))
    agg = ds.Aggregation(r=1.0, s=1.2)
    return {
        "swarm": ds.simulate(agg, x0, t_final=5.0),
        "large": simulate_large(
            agg, uniform_start(3000, s=1.2, rng=1), dt=0.05, steps=20, positions_every=1
        ),
        "unicycle": run_encounter(EncounterParams(t_final=5.0), seed=1),
        "localization": run_localization(LocalizationParams(steps=12), seed=1),
        "navigation": run_navigation(
            q_e0=[0.0, 0.0],
            q_p0=[-2.0, 1.0],
            q_G=[10.0, 0.0],
            target_center=[5.0, 3.0],
            target_radius=1.0,
            steps=30,
        ),
        "vicsek": run_vicsek(VicsekParams(n=50, steps=30, record_every=5), seed=1),
        "flocking": run_flocking(FlockingParams(n=8, t_final=1.0), seed=1),
        "guidance": run_guidance(GuidanceParams(agents=300, steps=40), seed=1),
        "track-guidance": run_track_guidance(TrackGuidanceParams(agents=20, steps=30), seed=1),
    }


@pytest.fixture(scope="module")
def runs():
    return _runs()


def test_frame_indices_keep_the_ends_and_decimate_evenly():
    np.testing.assert_array_equal(frame_indices(5, 10), np.arange(5))
    idx = frame_indices(1001, 11)
    np.testing.assert_array_equal(idx, np.arange(0, 1001, 100))


def test_every_run_kind_animates_to_a_gif_that_loads_back(runs, tmp_path):
    for name, res in runs.items():
        path = animate(res, tmp_path / f"{name}.gif", max_frames=6, dpi=40)
        frames = iio.imread(path, index=None)
        assert frames.shape == (frame_count(res, 6), 240, 240, 3), name
        assert frames.std() > 10, name  # drawn, not blank
        assert not np.array_equal(frames[0], frames[-1]), name  # it moves
    assert not list(tmp_path.glob(".*"))  # no temporary file left


def test_mp4_has_every_frame(runs, tmp_path):
    path = animate(runs["swarm"], tmp_path / "run.mp4", max_frames=9, dpi=40)
    reader = imageio_ffmpeg.read_frames(str(path))
    meta = next(reader)
    assert tuple(meta["size"]) == (240, 240)
    assert sum(1 for _ in reader) == frame_count(runs["swarm"], 9) == 9


def test_a_failed_animation_writes_nothing(runs, tmp_path, monkeypatch):
    import distswarm.viz.animate as anim

    def boom(self, ax, k, before):
        if k > 0:
            raise RuntimeError("drawing failed")
        return ""

    monkeypatch.setattr(anim._Swarm, "draw", boom)
    with pytest.raises(RuntimeError, match="drawing failed"):
        animate(runs["swarm"], tmp_path / "run.gif", max_frames=4)
    assert list(tmp_path.iterdir()) == []


def test_bad_input(runs, tmp_path):
    with pytest.raises(ParameterError, match=r"must be one of \.gif, \.mp4, got 'run\.avi'"):
        animate(runs["swarm"], tmp_path / "run.avi")
    with pytest.raises(ParameterError, match=r"max_frames must be >= 2, got max_frames=1"):
        animate(runs["swarm"], tmp_path / "run.gif", max_frames=1)


def test_cli_animates_a_file_and_refuses_what_is_not_a_run(runs, tmp_path):
    f = runs["vicsek"].save(tmp_path / "run.nc")
    out = subprocess.run(
        [sys.executable, "-m", "distswarm", "animate", str(f), "--max-frames", "4"],
        capture_output=True,
        text=True,
    )
    assert out.returncode == 0, out.stderr
    assert (tmp_path / "run.gif").is_file() and "4 frames" in out.stdout
    (tmp_path / "notes.txt").write_text("not a run")
    out = subprocess.run(
        [sys.executable, "-m", "distswarm", "animate", str(tmp_path / "notes.txt")],
        capture_output=True,
        text=True,
    )
    assert out.returncode == 2 and "is not a netCDF-4 run file" in out.stderr
    out = subprocess.run(
        [sys.executable, "-m", "distswarm", "animate", str(f), "--out", str(tmp_path / "a.avi")],
        capture_output=True,
        text=True,
    )
    assert out.returncode == 2 and "must be one of .gif, .mp4" in out.stderr
