"""Layers that run one way (issue 13, item 3): the import-linter contracts hold, and
the backend switches are context variables."""

import shutil
import subprocess
import sys
import threading
import warnings
from pathlib import Path

import pytest

from distswarm import _kernels as kernels

ROOT = Path(__file__).resolve().parents[1]


def _lint(cwd: Path) -> subprocess.CompletedProcess:
    exe = shutil.which("lint-imports", path=str(Path(sys.executable).parent))
    assert exe, "import-linter is a test dependency ('.[test]')"
    return subprocess.run([exe], cwd=cwd, capture_output=True, text=True, timeout=300)


def test_the_layer_contracts_hold():
    run = _lint(ROOT)
    assert run.returncode == 0, run.stdout + run.stderr
    assert "Contracts: 2 kept, 0 broken." in run.stdout


def test_the_contracts_can_fail(tmp_path):
    """An upward import (a kernel importing the runner) is caught: the check can fail."""
    copy = tmp_path / "repo"
    shutil.copytree(ROOT / "src", copy / "src")
    shutil.copy(ROOT / "pyproject.toml", copy / "pyproject.toml")
    k = copy / "src" / "distswarm" / "_kernels" / "fields.py"
    k.write_text(k.read_text() + "\n\ndef _upward():\n    from ..sim import simulate  # noqa\n")
    env_path = str(copy / "src")
    exe = shutil.which("lint-imports", path=str(Path(sys.executable).parent))
    run = subprocess.run(
        [exe],
        cwd=copy,
        capture_output=True,
        text=True,
        timeout=300,
        env={"PYTHONPATH": env_path, "PATH": str(Path(sys.executable).parent)},
    )
    assert run.returncode != 0
    assert "distswarm._kernels is not allowed to import distswarm.sim" in run.stdout
    assert "distswarm._kernels.fields -> distswarm.sim" in run.stdout


def test_use_backend_is_per_thread():
    seen = {}

    def other():
        seen["other"] = kernels.backend()

    default = kernels.backend()
    with kernels.use_backend("reference"):
        t = threading.Thread(target=other)
        t.start()
        t.join()
        assert kernels.backend() == "reference"
    assert seen["other"] == default  # a thread the block did not run in keeps its own
    assert kernels.backend() == default


@pytest.mark.parametrize(
    "old, name, new",
    [
        ("distswarm.pursuit", "run_hijack", "distswarm.sim.hijack"),
        ("distswarm.localization", "run_localization", "distswarm.sim.localization"),
        ("distswarm.avoidance.encounters", "run_encounter", "distswarm.sim.encounters"),
        ("distswarm.avoidance.navigation", "run_navigation", "distswarm.sim.navigation"),
        ("distswarm.kernels", "cell_edges", "distswarm._kernels"),  # the kernels are private
        ("distswarm.behaviors.leader", "kalman_rank", "distswarm.behaviors.controllability"),
    ],
)
def test_moved_run_loops_keep_their_old_names_with_a_warning(old, name, new):
    import importlib

    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        f = getattr(importlib.import_module(old), name)
    assert f is getattr(importlib.import_module(new), name)
    assert any(f"moved to {new}.{name}" in str(x.message) for x in w)


def test_the_top_level_is_a_small_core_and_the_old_names_warn():
    import importlib

    import distswarm as ds

    assert len(ds.__all__) <= 30
    for name in ds.__all__:
        assert getattr(ds, name) is not None, name
    for name, home in ds._MOVED.items():
        assert name not in ds.__all__
        with warnings.catch_warnings(record=True) as w:
            warnings.simplefilter("always")
            obj = getattr(ds, name)
        assert obj is getattr(importlib.import_module(home), name)
        assert any(f"distswarm.{name} moved to {home}.{name}" in str(x.message) for x in w)
    # the subpackages are namespaces on the top level
    assert ds.graphs.laplacian is importlib.import_module("distswarm.graphs").laplacian


def test_every_cached_kernel_lives_in_one_file():
    """Numba's disk cache checks only the timestamp of the file holding a kernel: a kernel
    that inlines another from a second file would load stale builds after an edit there.
    So every compiled kernel of distswarm is defined in distswarm/_kernels/_compiled.py."""
    import importlib
    import pkgutil

    import numba

    import distswarm

    found, elsewhere = 0, []
    for info in pkgutil.walk_packages(distswarm.__path__, "distswarm."):
        if info.name.endswith("__main__"):
            continue
        mod = importlib.import_module(info.name)
        for name, obj in vars(mod).items():
            fn = None
            if isinstance(obj, numba.core.dispatcher.Dispatcher):
                fn = obj.py_func
            elif isinstance(obj, kernels._Kernel):
                fn = obj.py
            if fn is not None and fn.__module__ == info.name:  # defined here, not imported
                found += 1
                if info.name != "distswarm._kernels._compiled":
                    elsewhere.append(f"{info.name}.{name}")
    assert found >= 15
    assert not elsewhere, elsewhere
