"""Animations of every run kind (issue 17, item 1), read back with imageio."""

from __future__ import annotations

import subprocess
import sys

import imageio.v3 as iio
import imageio_ffmpeg
import numpy as np
import pytest

from distswarm.errors import ParameterError
from distswarm.viz.animate import animate, frame_count, frame_indices
from run_kinds import run_kinds


@pytest.fixture(scope="module")
def runs():
    return run_kinds()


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
    assert path.stat().st_mode & 0o777 == _plain_mode(tmp_path)  # the umask's, not 0600


def _plain_mode(folder):
    """The mode ``open`` gives a new file here."""
    probe = folder / "probe"
    probe.write_text("")
    mode = probe.stat().st_mode & 0o777
    probe.unlink()
    return mode


def test_mp4_has_every_frame(runs, tmp_path):
    path = animate(runs["swarm"], tmp_path / "run.mp4", max_frames=9, dpi=40)
    assert path.stat().st_mode & 0o777 == _plain_mode(tmp_path)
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
