"""The one parameter model (distswarm.params): validation, round trips, and every default once.

The meta-tests read each default from where a user meets it (the CLI's help
text, a sweep task's defaults, the library's entry points) and compare it with
the dataclass, field by field.
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib
import inspect
import json
import math
import pkgutil
import re

import numpy as np
import pytest

import distswarm
from distswarm import ParameterError
from distswarm.cli import build_parser, main
from distswarm.experiments.tasks import TASKS
from distswarm.params import (
    SYSTEMS,
    AggregationParams,
    CriticalSpeedParams,
    EncounterParams,
    HijackParams,
    LargeSwarmParams,
    LeaderFollowerParams,
    LocalizationParams,
)

ALL = (*SYSTEMS.values(), CriticalSpeedParams)


@pytest.mark.parametrize("cls", ALL, ids=lambda c: c.__name__)
def test_defaults_build_and_round_trip(cls):
    p = cls()
    d = p.to_dict()
    assert list(d) == [f.name for f in dataclasses.fields(cls)]
    assert cls.from_dict(d) == p
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.__setattr__(next(iter(d)), None)
    with pytest.raises(TypeError):  # keyword-only
        cls(*d.values())


def test_errors_name_the_parameter_the_bound_and_the_value():
    cases = [
        (lambda: AggregationParams(n=1), "n must be >= 2, got n=1"),
        (lambda: AggregationParams(s_over_r=1.0), "s_over_r must be > 1, got s_over_r=1.0"),
        (lambda: AggregationParams(r=-2), "r must be > 0, got r=-2.0"),
        (lambda: AggregationParams(tol=0.0), "tol must be > 0, got tol=0.0"),
        (lambda: AggregationParams(method="rk4"), "method must be one of continuous, discrete"),
        (lambda: AggregationParams(n=12.5), "n must be an integer, got n=12.5"),
        (lambda: AggregationParams(n=True), "n must be an integer, got n=True"),
        (lambda: AggregationParams(dt=math.nan), "dt must be finite, got dt=nan"),
        (lambda: AggregationParams(t_final="300"), "t_final must be a real number"),
        (lambda: LocalizationParams(agents=0), "agents must be >= 1, got agents=0"),
        (lambda: HijackParams(side=0), "side must be one of 1, -1, got side=0"),
        (lambda: HijackParams(approach_speed=1.5), "approach_speed must be <= 1"),
        (lambda: HijackParams(approach="yes"), "approach must be true or false"),
        (lambda: CriticalSpeedParams(rel_tol=1.0), "rel_tol must be < 1, got rel_tol=1.0"),
        (lambda: LeaderFollowerParams(reference="ramp"), "reference='ramp' needs ramp_end"),
        (
            lambda: LeaderFollowerParams(reference="ramp", t0=2.0, ramp_end=1.0),
            "ramp_end must be > t0=2, got ramp_end=1.0",
        ),
        (lambda: LeaderFollowerParams(reference="waypoints"), "needs waypoints"),
        (lambda: EncounterParams(policy="fast"), "policy must be one of deterministic"),
        (lambda: LargeSwarmParams(steps=0), "steps must be >= 1, got steps=0"),
    ]
    for make, message in cases:
        with pytest.raises(ParameterError) as err:
            make()
        assert message in str(err.value), (message, str(err.value))


def test_an_int_is_taken_as_a_float_and_the_value_kept():
    p = AggregationParams(r=2, t_final=10)
    assert type(p.r) is float and p.r == 2.0 and p.s == pytest.approx(2.4)
    assert dataclasses.replace(p, n=30).n == 30
    with pytest.raises(ParameterError, match="n must be >= 2"):
        dataclasses.replace(p, n=0)


def test_from_dict_refuses_unknown_keys_listing_the_valid_ones():
    with pytest.raises(ParameterError) as err:
        AggregationParams.from_dict({"n": 5, "s_overr": 1.3}, source="my.toml")
    msg = str(err.value)
    assert msg.startswith("my.toml: unknown aggregation parameter(s) s_overr; valid: n, r, ")
    assert "tol" in msg
    with pytest.raises(ParameterError, match=r"^my\.toml: n must be >= 2, got n=1$"):
        AggregationParams.from_dict({"n": 1}, source="my.toml")


# -- every default defined once ------------------------------------------------------------


def _subparser(*names):
    p = build_parser()
    for name in names:
        action = next(a for a in p._actions if isinstance(a, argparse._SubParsersAction))
        p = action.choices[name]
    return p


def _help_defaults(*names) -> dict:
    """``{flag: default text}`` read from the rendered ``--help`` of a subcommand."""
    text = _subparser(*names).format_help().split("options:", 1)[1]  # past the usage line
    blocks = re.split(r"\n(?=  -)", text)  # one block per option, as argparse lays them out
    out = {}
    for block in blocks:
        flat = re.sub(r"\s+", " ", block).strip()
        m = re.search(r"\(default: ([^()]*)\)$", flat)
        if m and flat.startswith("--"):
            out[flat.split()[0].rstrip(",")] = m.group(1)
    return out


def _show(v):
    if v is None:
        return "none"
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return f"{v:g}"
    return str(v)


@pytest.mark.parametrize("system", list(SYSTEMS))
def test_cli_help_states_the_dataclass_default_of_every_field(system):
    cls = SYSTEMS[system]
    shown = _help_defaults("run", system)
    for name, default in cls.defaults().items():
        flag = cls.info()[name].flag
        assert flag in shown, f"distswarm run {system} --help gives no default for {flag}"
        assert shown[flag] == _show(default), (system, flag, shown[flag], default)
    assert shown["--seed"] == "0"
    # and the parsed flag, when not given, leaves the dataclass to decide
    args = build_parser().parse_args(["run", system])
    assert all(getattr(args, name) is None for name in cls.defaults())


def test_sweep_task_defaults_are_the_dataclass_defaults():
    compared = 0
    for kind in TASKS.values():
        assert kind.system is not None, kind.name
        system = kind.system.defaults()
        for name, value in kind.defaults.items():
            if name in system:
                assert value == system[name] and type(value) is type(system[name]), (
                    kind.name,
                    name,
                )
                compared += 1
    assert compared >= 30


def test_library_entry_points_default_to_the_dataclass():
    from distswarm.sim.encounters import run_encounter
    from distswarm.sim.hijack import HIJACK_DEFAULTS, run_hijack
    from distswarm.sim.localization import run_localization

    for func in (run_encounter, run_localization, run_hijack):
        sig = inspect.signature(func)
        assert sig.parameters["params"].default is None, func.__name__
    assert dict(HIJACK_DEFAULTS) == HijackParams().to_dict()
    res = run_localization(LocalizationParams(steps=5), seed=1)
    assert {k: res.parameters[k] for k in LocalizationParams.info()} == LocalizationParams(
        steps=5
    ).to_dict()


def test_scenarios_use_the_dataclass_defaults_where_they_do_not_say_otherwise():
    from distswarm.scenarios.localization import LOCALIZATION_SCENARIOS, LocalizationScenario

    d = LocalizationParams()
    for f in dataclasses.fields(LocalizationScenario):
        if f.name in LocalizationParams.info():
            assert f.default == getattr(d, f.name), f.name
    assert LOCALIZATION_SCENARIOS  # the registry holds them


def test_no_public_function_takes_var_keywords():
    found = []
    seen = set()
    for m in pkgutil.walk_packages(distswarm.__path__, "distswarm."):
        if any(part.startswith("_") for part in m.name.split(".")):
            continue
        mod = importlib.import_module(m.name)
        for name in getattr(mod, "__all__", []):
            obj = getattr(mod, name)
            if inspect.isfunction(obj):
                targets = [(name, obj)]
            elif inspect.isclass(obj):
                targets = [
                    (f"{name}.{k}", v)
                    for k, v in vars(obj).items()
                    if inspect.isfunction(v) and (not k.startswith("_") or k == "__init__")
                ]
            else:
                continue
            for qualname, f in targets:
                if (f.__module__, f.__qualname__) in seen:
                    continue
                seen.add((f.__module__, f.__qualname__))
                kinds = [p.kind for p in inspect.signature(f).parameters.values()]
                if inspect.Parameter.VAR_KEYWORD in kinds:
                    found.append(f"{m.name}.{qualname}")
    assert len(seen) > 100  # the walk reached the API
    assert found == []


# -- the CLI reads TOML and flags through the dataclasses ------------------------------------


def test_toml_with_table_and_top_level_settings_is_refused_naming_both(tmp_path, capsys):
    cfg = tmp_path / "run.toml"
    cfg.write_text("s_over_r = 1.4\n[aggregation]\nn = 6\ns_over_r = 1.2\n")
    assert main(["run", "aggregation", str(cfg)]) == 2
    err = capsys.readouterr().err
    assert "both in the [aggregation] table and at the top level" in err
    assert "s_over_r=1.4 (the table has 1.2)" in err
    cfg.write_text("[aggregation]\nn = 4\nt_final = 1.0\n[leader-follower]\nn = 9\n")  # shared
    assert main(["run", "aggregation", str(cfg), "--json", "--no-figures"]) in (0, 1)
    assert json.loads(capsys.readouterr().out)["metrics"]["n"] == 4


def test_toml_unknown_key_and_wrong_type(tmp_path, capsys):
    cfg = tmp_path / "run.toml"
    cfg.write_text("[leader-follower]\nspeeed = 0.1\n")
    assert main(["run", "leader-follower", str(cfg)]) == 2
    err = capsys.readouterr().err
    assert "unknown key(s) speeed; valid: n, r, s_over_r, mode" in err and "seed" in err
    cfg.write_text("[localization]\nagents = 'many'\n")
    assert main(["run", "localization", str(cfg)]) == 2
    assert "agents must be int, got agents='many'" in capsys.readouterr().err


def test_flag_wins_over_the_file(tmp_path, capsys):
    cfg = tmp_path / "run.toml"
    cfg.write_text("[aggregation]\nn = 5\nt_final = 1.0\nmethod = 'discrete'\n")
    assert main(["run", "aggregation", str(cfg), "--n", "4", "--json", "--no-figures"]) in (0, 1)
    summary = json.loads(capsys.readouterr().out)
    assert summary["metrics"]["n"] == 4  # the flag
    assert summary["metrics"]["final_time"] <= 1.0  # the file's t_final
    assert summary["parameters"]["method"] == "discrete"  # the file's method


def test_positions_and_a_different_n_are_refused_naming_both(tmp_path, capsys):
    pos = tmp_path / "pos.csv"
    rng = np.random.default_rng(0)
    np.savetxt(pos, rng.uniform(0, 1.0, size=(5, 2)), delimiter=",")
    assert main(["run", "aggregation", "--positions", str(pos), "--n", "30"]) == 2
    err = capsys.readouterr().err
    assert f"n=30 conflicts with positions='{pos}', which holds 5 agents" in err


# -- the help loads no heavy stack -----------------------------------------------------------

HEAVY = ("casadi", "pandas", "dask", "distributed", "matplotlib", "numba", "xarray", "scipy")


@pytest.mark.parametrize(
    "argv",
    [
        ["--help"],
        ["run", "--help"],
        *(["run", name, "--help"] for name in SYSTEMS),
        ["sweep", "--help"],
        ["reproduce", "--help"],
        ["plot", "--help"],
        ["check", "--help"],
    ],
    ids=" ".join,
)
def test_help_loads_no_heavy_stack(argv):
    import subprocess
    import sys

    code = (
        "import sys\n"
        "from distswarm.cli import main\n"
        "try:\n"
        f"    main({argv!r})\n"
        "except SystemExit as e:\n"
        "    assert e.code == 0, e.code\n"
        f"print('LOADED', [m for m in {HEAVY!r} if m in sys.modules])\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=True
    ).stdout
    assert "usage: distswarm" in out
    assert out.strip().splitlines()[-1] == "LOADED []", out[-500:]


def test_every_public_rng_is_keyword_only():
    """One randomness convention (issue 13, item 6): ``rng`` is keyword-only wherever a public
    function or method takes it (the controllers' ``control(i, t, poses, velocities, dt, rng)``
    is the runner's calling protocol, not an API, and is left out)."""
    import importlib
    import inspect
    import pkgutil

    import distswarm

    seen, bad = 0, []
    for info in pkgutil.walk_packages(distswarm.__path__, "distswarm."):
        if any(part.startswith("_") for part in info.name.split(".")[1:]):
            continue  # private modules (check_rng takes what it checks)
        mod = importlib.import_module(info.name)
        for name in getattr(mod, "__all__", []):
            obj = getattr(mod, name)
            targets = [(name, obj)] if inspect.isfunction(obj) else []
            if inspect.isclass(obj):
                targets += [
                    (f"{name}.{m}", f)
                    for m, f in vars(obj).items()
                    if inspect.isfunction(f) and not m.startswith("_") and m != "control"
                ]
            for qual, f in targets:
                p = inspect.signature(f).parameters.get("rng")
                if p is not None:
                    seen += 1
                    if p.kind is not p.KEYWORD_ONLY:
                        bad.append(f"{info.name}.{qual}")
    assert seen >= 8  # the walk found them
    assert not bad, bad
