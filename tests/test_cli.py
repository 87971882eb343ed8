"""The command line: run, reproduce, errors."""

import json
import os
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


@pytest.mark.slow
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
    # every scenario's run.nc re-checks and redraws from the file alone, as the run did
    import matplotlib.image

    from distswarm.scenarios import all_scenarios

    folders = sorted(p.parent for p in out.glob("*/run.nc"))
    assert {d.name for d in folders} == set(all_scenarios())
    for d in folders:
        proc = subprocess.run(
            [sys.executable, "-m", "distswarm", "check", str(d / "run.nc"), "--json"],
            capture_output=True,
            text=True,
            check=True,
        )
        checked = json.loads(proc.stdout)["claims"]
        recorded = json.loads((d / "summary.json").read_text())["claims"]
        if d.name.startswith("fig6.3"):  # the claims over 200 seeds need their 200 runs
            assert checked == recorded[:1] and len(recorded) > 1, d.name
        else:
            assert checked == recorded, d.name
        main(["plot", str(d / "run.nc")])
        np.testing.assert_array_equal(
            matplotlib.image.imread(d / "run.png"),
            matplotlib.image.imread(d / "run.plot.png"),
            err_msg=d.name,
        )


# -- what a newcomer trips over (issue 22) ---------------------------------------------------


def _strict_load(path):
    """``json.load`` that refuses NaN and Infinity, as strict parsers (JavaScript, jq) do."""

    def refuse(token):
        raise ValueError(f"{path}: {token} is not JSON")

    with open(path, encoding="utf-8") as fh:
        return json.load(fh, parse_constant=refuse)


def test_every_json_the_run_commands_write_is_strict(tmp_path, capsys):
    runs = {
        "agg": ["run", "aggregation", "--n", "5", "--t-final", "2"],
        "pur": ["run", "pursuit", "--method", "ltv", "--t-final", "1.5"],  # no switch: NaN
        "loc": ["run", "localization", "--steps", "20"],
        "avo": ["run", "avoidance", "--t-final", "5"],
        "big": ["run", "large", "--n", "300", "--steps", "3", "--no-progress"],
    }
    for name, argv in runs.items():
        figures = ["--no-figures"] if name != "big" else []
        assert main([*argv, "--out", str(tmp_path / name), *figures]) in (0, 1)
        capsys.readouterr()
    files = sorted(tmp_path.rglob("*.json"))
    assert len(files) == len(runs)
    loaded = {f.parent.name: _strict_load(f) for f in files}
    assert loaded["pur"]["metrics"]["switch_time"] is None  # NaN written as null
    # and --json on stdout is strict too
    assert main(["run", "pursuit", "--method", "ltv", "--t-final", "1.5", "--json"]) == 0
    out = capsys.readouterr().out
    summary = json.loads(out, parse_constant=lambda t: pytest.fail(t))
    assert summary["metrics"]["switch_time"] is None


def test_files_follow_the_umask(tmp_path):
    # a fresh process under umask 027: distswarm reads the umask once, when it loads
    argv = ["run", "aggregation", "--n", "4", "--t-final", "1", "--out", str(tmp_path)]
    subprocess.run(
        [sys.executable, "-m", "distswarm", *argv],
        preexec_fn=lambda: os.umask(0o027),
        capture_output=True,
        timeout=300,
    )
    for name in ("run.nc", "summary.json", "run.png"):
        assert (tmp_path / name).stat().st_mode & 0o777 == 0o640, name


def test_positions_csv_with_a_header(tmp_path, capsys):
    rng = np.random.default_rng(1)
    x = ds.random_connected(6, r=1.0, s=1.2, rng=rng)
    plain, header, extra = tmp_path / "a.csv", tmp_path / "b.csv", tmp_path / "c.csv"
    hashed, bom = tmp_path / "e.csv", tmp_path / "f.csv"
    np.savetxt(plain, x, delimiter=",")
    np.savetxt(header, x, delimiter=",", header="x,y", comments="")
    np.savetxt(hashed, x, delimiter=",", header="x,y")  # NumPy's default: '# x,y'
    bom.write_text("\ufeffx,y\n" + plain.read_text(), encoding="utf-8")
    swapped = np.c_[np.arange(6), x[:, 1], x[:, 0]]
    np.savetxt(extra, swapped, delimiter=",", header="id,y,x", comments="")
    results = []
    for f in (plain, header, hashed, bom, extra):
        argv = ["run", "aggregation", "--positions", str(f), "--t-final", "1", "--json"]
        assert main(argv) in (0, 1)
        cap = capsys.readouterr()
        results.append(json.loads(cap.out)["metrics"])
    assert "read columns x, y of" in cap.err and "columns 3, 2 of 3" in cap.err
    assert all(r == results[0] for r in results[1:])
    bad = tmp_path / "d.csv"
    bad.write_text("a,b\n1,2\n3,4\n")
    assert main(["run", "aggregation", "--positions", str(bad)]) == 2
    assert "names no 'x' and 'y' columns" in capsys.readouterr().err


def test_warnings_are_one_line_each(tmp_path, capsys):
    pos = tmp_path / "far.csv"
    np.savetxt(pos, [[0, 0], [1, 0], [10, 0], [11, 0]], delimiter=",")
    main(["run", "aggregation", "--positions", str(pos), "--t-final", "1"])
    err = [line for line in capsys.readouterr().err.splitlines() if "warning" in line]
    head = "distswarm: warning: DisconnectedStartWarning: "
    assert err and all(line.startswith(head) for line in err)
    assert not any(".py:" in line for line in err)


def test_a_flag_typo_shows_the_subcommand_usage_and_the_closest_flag(capsys):
    with pytest.raises(SystemExit) as stop:
        main(["run", "aggregation", "--sead", "3"])
    assert stop.value.code == 2
    err = capsys.readouterr().err
    assert err.startswith("usage: distswarm run aggregation")
    assert "unrecognized arguments: --sead" in err and "did you mean --seed?" in err
    with pytest.raises(SystemExit):
        main(["sweep", "--wrokers", "2"])
    err = capsys.readouterr().err
    assert err.startswith("usage: distswarm sweep") and "did you mean --workers?" in err


def test_a_run_without_out_says_nothing_was_saved(capsys):
    main(["run", "aggregation", "--n", "4", "--t-final", "1"])
    assert "nothing saved: give --out DIR" in capsys.readouterr().out


def test_resumed_large_run_reports_the_steps_it_ran(tmp_path, capsys):
    argv = ["run", "large", "--n", "400", "--steps", "4", "--no-progress", "--out", str(tmp_path)]
    assert main(argv) == 0
    first = _strict_load(tmp_path / "summary.json")
    assert first["steps_run"] == 4 and first["agent_steps_per_second"] > 0
    capsys.readouterr()
    assert main(argv) == 0
    assert "resumed from the checkpoint" in capsys.readouterr().out
    again = _strict_load(tmp_path / "summary.json")
    assert again["resumed_from_step"] == 4 and again["steps_run"] == 0
    assert again["agent_steps_per_second"] is None


# -- figures that tell what happened (issue 22, item 7) ---------------------------------


def _texts(fig):
    """The panels' titles (a twin axis has none of its own) and the figure's."""
    titles = [ax.get_title() for ax in fig.axes if ax.get_title()]
    assert len(titles) >= 2, titles  # every panel is named
    return [*titles, fig._suptitle.get_text() if fig._suptitle else ""]


def test_swarm_figure_titles_status_and_time_axis():
    from distswarm.viz import plot_leader_run, plot_run

    x0 = ds.random_connected(6, r=1.0, s=1.2, rng=np.random.default_rng(0))
    long = ds.simulate(ds.Aggregation(r=1.0, s=1.2), x0, t_final=60.0)
    short = ds.simulate(ds.Aggregation(r=1.0, s=1.2), x0, t_final=2.0)
    for res in (long, short):
        fig = plot_run(res, title="")
        assert all(t and not t.startswith(":") for t in _texts(fig)), _texts(fig)
        note = fig._suptitle.get_text()
        assert res.status.value in note
        assert f"at the end {res.min_distance[-1]:.3g}" in note
        assert f"min distance over the run {res.min_distance.min():.3g}" in note
    # time on a symlog axis where the record spans decades, linear where it does not
    assert plot_run(long).axes[1].get_xscale() == "symlog"
    assert plot_run(short).axes[1].get_xscale() == "linear"
    ref = ds.behaviors.Step.polar(0.05)
    lf = ds.behaviors.LeaderFollower(r=1.0, s=1.2, leader=0, mode="feedback", reference=ref)
    fig = plot_leader_run(ds.simulate(lf, x0, t_final=1.0), lf, title="")
    assert all(t and not t.startswith(":") for t in _texts(fig))


def test_hijack_figure_marks_the_switch_only_after_an_approach():
    from distswarm.params import HijackParams
    from distswarm.sim.hijack import run_hijack
    from distswarm.viz import plot_hijack

    def switch_lines(res):
        return [ln for ln in plot_hijack(res).axes[1].lines if ln.get_label() == "approach → force"]

    plain = run_hijack(HijackParams(method="ltv", t_final=0.5, horizon=5))
    assert not switch_lines(plain)  # no approach: nothing switched at t = 0
    approach = run_hijack(HijackParams(method="ltv", t_final=12.0, horizon=8, approach=True))
    mode = approach.info["mode"][:, 1]
    assert np.any(mode == 1), "the approach switched to forcing"
    (line,) = switch_lines(approach)
    assert line.get_xdata()[0] == approach.times[int(np.argmax(mode == 1))] > 0


def test_run_claim_lines_carry_the_caveat_and_name_the_mode(capsys):
    argv = ["run", "aggregation", "--n", "6", "--t-final", "4"]
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert "[FAILS]" in out and "a result, not a bug report: docs/claims.md" in out
    assert "min distance over the run" in out
    argv = ["run", "leader-follower", "--n", "6", "--t-final", "2", "--mode", "feedback"]
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert "with a feedback leader (stubborn, with input u_ℓ = u_ref(1 − ψ))" in out
    assert "stubborn leader the centroid" not in out


# -- progress while running (issue 22, item 1) --------------------------------------------


def _stderr_on_a_terminal(argv, cwd):
    """Run ``distswarm argv`` with stderr on a pseudo-terminal (as a user at a shell has it);
    return (stdout, what reached the terminal)."""
    import fcntl
    import pty
    import struct
    import termios

    master, slave = pty.openpty()
    # a terminal 120 columns wide (a new pty is 0 x 0, where tqdm draws nothing)
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 120, 0, 0))
    proc = subprocess.Popen(
        [sys.executable, "-m", "distswarm", *argv],
        cwd=cwd,
        stdout=subprocess.PIPE,
        stderr=slave,
    )
    os.close(slave)
    chunks = []
    while True:
        try:
            data = os.read(master, 4096)
        except OSError:  # EIO: the child closed the terminal
            break
        if not data:
            break
        chunks.append(data)
    out = proc.stdout.read().decode()
    assert proc.wait(timeout=600) == 0, b"".join(chunks).decode(errors="replace")[-2000:]
    os.close(master)
    return out, b"".join(chunks).decode(errors="replace")


def test_reproduce_run_and_sweep_show_progress_on_a_terminal_and_not_under_json(tmp_path):
    _, err = _stderr_on_a_terminal(
        ["reproduce", "--only", "cor1-hexagon", "--no-figures", "--out", "rep"], tmp_path
    )
    assert "reproduce" in err and "1/1" in err and "scenario" in err
    out, err = _stderr_on_a_terminal(
        ["reproduce", "--only", "cor1-hexagon", "--no-figures", "--out", "rep2", "--json"],
        tmp_path,
    )
    assert "scenario" not in err and json.loads(out)  # stdout: the claims, nothing else
    _, err = _stderr_on_a_terminal(["run", "aggregation", "--n", "6", "--t-final", "30"], tmp_path)
    assert "simulating" in err
    out, err = _stderr_on_a_terminal(
        ["run", "aggregation", "--n", "6", "--t-final", "30", "--json"], tmp_path
    )
    assert "simulating" not in err and json.loads(out)["system"] == "aggregation"
    spec = tmp_path / "s.toml"
    spec.write_text('task = "aggregation"\nreplicas = 2\nseed = 1\n[grid]\nn = [5, 6]\n')
    _, err = _stderr_on_a_terminal(["sweep", str(spec), "--out", "sw", "--serial"], tmp_path)
    assert "sweep sweep" in err and "4/4" in err and "task" in err
