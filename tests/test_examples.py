"""The examples run (issue 22, item 8): each script in a fresh process, the notebook cell by
cell, and what they write loads back with the tools users use."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import xarray as xr

import distswarm as ds

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def _run(script: str, cwd: Path, *args: str) -> str:
    proc = subprocess.run(
        [sys.executable, str(EXAMPLES / script), *args],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    for word in ("CompiledPathWarning", "DeprecationWarning"):  # the examples run clean
        assert word not in proc.stderr, proc.stderr[-2000:]
    return proc.stdout


def test_aggregation_example(tmp_path):
    out = _run("01_aggregation.py", tmp_path)
    assert "rigid: True" in out and "rebuilt behaviour: Aggregation(r=1.0, s=1.2)" in out
    res = ds.load(tmp_path / "aggregation.nc")
    assert res.system == "aggregation" and res.n == 12
    assert (tmp_path / "aggregation.png").stat().st_size > 10_000


def test_custom_potential_example_forms_a_lattice(tmp_path):
    out = _run("02_custom_potential.py", tmp_path)
    assert "'type': '__main__:SoftLennardJones'" in out
    with xr.open_dataset(tmp_path / "lattice.nc") as f:
        pos = f["positions"].values[-1]
        edges = f["final_edges"].values
    d = np.linalg.norm(pos[edges[:, 0]] - pos[edges[:, 1]], axis=1)
    # a triangular patch of 19: every neighbour pair at the potential's minimum, sigma = 1
    assert len(edges) >= 36 and np.allclose(d, 1.0, atol=1e-3)
    # the file says why this one cannot be rebuilt in another process
    with pytest.raises(ds.ParameterError, match=r"defined in a script \(__main__\)"):
        ds.load(tmp_path / "lattice.nc").behavior()


def test_files_example_gives_a_table(tmp_path):
    out = _run("03_files_to_xarray_pandas.py", tmp_path)
    assert "distswarm-run/2 leader-follower" in out
    table = pd.read_csv(tmp_path / "leader.csv", index_col="time")
    assert list(table.columns) == [
        "potential", "edge_count", "min_distance", "max_speed", "centroid_x", "centroid_y"
    ]  # fmt: skip
    run = ds.load(tmp_path / "leader.nc")
    np.testing.assert_allclose(table["potential"].to_numpy(), run.potential, rtol=1e-12)


@pytest.mark.parametrize("mode", ["serial", pytest.param("local", marks=pytest.mark.slow)])
def test_sweep_example(tmp_path, mode):
    out = _run("04_sweep.py", tmp_path, mode)
    assert "16 tasks ran, 0 failed" in out
    table = pd.read_parquet(tmp_path / "sweep" / "results.parquet")
    assert len(table) == 16 and set(table["s_over_r"]) == {1.2, 1.5}


def test_the_notebook_runs_cell_by_cell(tmp_path, monkeypatch, capsys):
    nb = json.loads((EXAMPLES / "tour.ipynb").read_text())
    code = [c for c in nb["cells"] if c["cell_type"] == "code"]
    assert len(code) >= 5 and all(not c["outputs"] for c in code)  # kept without outputs
    monkeypatch.chdir(tmp_path)
    namespace: dict = {"__name__": "__main__"}
    for k, cell in enumerate(code):
        try:
            exec(compile("".join(cell["source"]), f"tour.ipynb[{k}]", "exec"), namespace)
        except Exception as exc:  # name the cell that broke
            raise AssertionError(f"notebook cell {k} failed: {exc!r}") from exc
    out = capsys.readouterr().out
    assert "leader LeaderFollower" not in out  # printed as the loaded types below
    assert "SimulationResult leader-follower" in out and "LocalizationResult localization" in out
    assert "UnicycleResult avoidance EncounterParams(" in out


def test_the_readme_and_docs_python_blocks_run_without_deprecated_names(tmp_path):
    """Each ```python block of README.md and of the site's pages (docs/*.md) runs on its
    own, with no DeprecationWarning from distswarm (the 10⁶-agent block is the
    benchmark's, left out)."""
    import re

    root = EXAMPLES.parent
    pages = [root / "README.md", *sorted((root / "docs").glob("*.md"))]
    ran = 0
    for page in pages:
        blocks = re.findall(r"```python\n(.*?)```", page.read_text(encoding="utf-8"), re.S)
        for k, block in enumerate(blocks):
            if "1_000_000" in block or "1000000" in block:
                continue
            script = tmp_path / f"{page.stem}_{k}.py"
            script.write_text(
                "import warnings\nwarnings.simplefilter('error', DeprecationWarning)\n" + block
            )
            proc = subprocess.run(
                [sys.executable, str(script)],
                cwd=tmp_path,
                capture_output=True,
                text=True,
                timeout=600,
            )
            where = f"{page.name} block {k}"
            assert proc.returncode == 0, f"{where}:\n{block}\n{proc.stderr[-1500:]}"
            ran += 1
    assert ran >= 7  # 7 when the pages were cut from the README (issue 18)
