"""The command line: run, reproduce, errors."""

import json
import subprocess
import sys

import numpy as np
import pytest

import distswarm as ds
from distswarm.cli import main

SUMMARY_KEYS = {"version", "parameters", "seed", "status", "metrics", "claims"}
METRIC_KEYS = {"final_potential", "min_distance", "centroid_drift", "connected", "edges"}
CLAIM_KEYS = {"scenario", "reference", "claim", "measured", "holds"}


def test_run_aggregation_writes_files_and_json(tmp_path, capsys):
    out = tmp_path / "run"
    rc = main(
        [
            "run",
            "aggregation",
            "--n",
            "8",
            "--s-over-r",
            "1.2",
            "--seed",
            "3",
            "--out",
            str(out),
            "--json",
        ]
    )
    assert rc == 0
    summary = json.loads(capsys.readouterr().out)
    assert SUMMARY_KEYS <= set(summary)
    assert METRIC_KEYS <= set(summary["metrics"])
    assert all(CLAIM_KEYS <= set(c) for c in summary["claims"])
    assert summary["seed"] == 3 and summary["version"] == ds.__version__
    assert json.loads((out / "summary.json").read_text()) == summary
    assert (out / "run.png").stat().st_size > 1000
    res = ds.load(out / "run.nc")
    # the summary is measured on the recorded run, which replays from the seed
    x0 = ds.random_connected(8, r=1.0, s=1.2, rng=np.random.default_rng(3))
    np.testing.assert_array_equal(res.positions[0], x0)
    assert summary["metrics"]["edges"] == len(res.final_edges)
    assert summary["metrics"]["final_potential"] == pytest.approx(res.potential[-1])


def test_run_from_toml_with_override(tmp_path, capsys):
    cfg = tmp_path / "s.toml"
    cfg.write_text("[aggregation]\nn = 6\ns_over_r = 1.3\nseed = 2\nmethod = 'discrete'\n")
    assert main(["run", "aggregation", str(cfg), "--seed", "4", "--json", "--no-figures"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["seed"] == 4
    assert summary["parameters"]["method"] == "discrete" and summary["parameters"]["n"] == 6


def test_run_from_positions_file(tmp_path, capsys):
    x = ds.lattice(7, spacing=1.1, kind="triangular")
    np.savetxt(tmp_path / "x.csv", x, delimiter=",")
    assert main(["run", "aggregation", "--positions", str(tmp_path / "x.csv"), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["metrics"]["n"] == 7


@pytest.mark.parametrize(
    "argv, match",
    [
        (["run", "aggregation", "--s-over-r", "0.9"], "s_over_r must be > 1, got s_over_r=0.9"),
        (["run", "aggregation", "--n", "1"], "n must be >= 2, got n=1"),
        (["run", "aggregation", "--tol", "-1"], "tol must be > 0, got tol=-1.0"),
        (["run", "aggregation", "missing.toml"], "config file not found: missing.toml"),
        (["reproduce", "--only", "fig9.9"], "unknown scenario 'fig9.9'"),
    ],
)
def test_cli_user_errors_are_one_line(argv, match, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert match in err and "\n" not in err and "Traceback" not in err


def test_bad_positions_file(tmp_path, capsys):
    (tmp_path / "x.csv").write_text("0,0\n1,oops\n")
    assert main(["run", "aggregation", "--positions", str(tmp_path / "x.csv")]) == 2
    assert "could not be read" in capsys.readouterr().err
    np.savetxt(tmp_path / "y.csv", [[0, 0], [1, 1], [1, 1]], delimiter=",")
    assert main(["run", "aggregation", "--positions", str(tmp_path / "y.csv")]) == 2
    assert "coincident agents 1 and 2" in capsys.readouterr().err


def test_toml_unknown_key_and_wrong_type(tmp_path, capsys):
    cfg = tmp_path / "bad.toml"
    cfg.write_text("n = 6\nsover = 1.2\n")
    assert main(["run", "aggregation", str(cfg)]) == 2
    assert "unknown key(s) sover" in capsys.readouterr().err
    cfg.write_text("n = 'six'\n")
    assert main(["run", "aggregation", str(cfg)]) == 2
    assert "n must be int, got n='six'" in capsys.readouterr().err


def test_reproduce_writes_figures_and_claims(tmp_path):
    out = tmp_path / "rep"
    proc = subprocess.run(
        [sys.executable, "-m", "distswarm", "reproduce", "--out", str(out)],
        capture_output=True,
        text=True,
        check=True,
    )
    assert "claims held" in proc.stdout
    claims = json.loads((out / "claims.json").read_text())
    assert all(CLAIM_KEYS <= set(c) for c in claims)
    names = {c["scenario"] for c in claims}
    assert {"fig4.4a", "fig4.4b", "fig4.4c", "fig4.4d", "fig4.7-n6", "fig4.7-n12"} <= names
    assert {"fig5.2a", "fig5.2b", "fig5.4", "eq5.3-mixed", "fig6.3", "fig6.3-microscopic"} <= names
    for f in ("fig4_4.png", "fig4_7.png", "fig5_2.png", "fig5_4.png", "fig6_3.png", "claims.md"):
        assert (out / f).stat().st_size > 500
    md = (out / "claims.md").read_text()
    assert md.count("\n| ") == len(claims) + 2  # header, rule, one row per claim
    # claims are measured: the continuous potential holds everywhere, and the
    # summary's numbers are those of the saved runs
    for c in claims:
        if c["claim"].startswith("the continuous all-pairs potential"):
            assert c["holds"]
    lead = json.loads((out / "fig5.2b" / "summary.json").read_text())["leader_metrics"]
    assert (
        lead["time_to_disconnect"]
        == ds.load(out / "fig5.2b" / "run.nc").events_of("connectivity_lost")[0].time
    )
    res = ds.load(out / "fig4.4b" / "run.nc")
    summary = json.loads((out / "fig4.4b" / "summary.json").read_text())
    assert summary["metrics"]["edges"] == len(res.final_edges)
    assert summary["parameters"]["scenario"]["s_over_r"] == 1.2
