"""One recorded run: every file distswarm writes loads, round-trips its parameters, and
redraws and re-checks from the file alone as it did at run time."""

import json
from pathlib import Path

import matplotlib.image
import numpy as np
import pytest
import xarray as xr

import distswarm as ds
from distswarm._serial import SerialisationError, from_repr, from_spec, to_spec
from distswarm.cli import main
from distswarm.params import SYSTEMS
from distswarm.potentials import PairPotential
from distswarm.records import RecordedRun
from distswarm.sim.files import FORMATS, _reader

DATA = Path(__file__).parent / "data"
# the user potentials below run on the reference path, and say so: not what is tested here
pytestmark = pytest.mark.filterwarnings("ignore::distswarm.potentials.CompiledPathWarning")

# (system, flags given, the same settings as the parameter dataclass's keys)
RUNS = [
    ("aggregation", ["--n", "6", "--t-final", "4", "--seed", "2"], {"n": 6, "t_final": 4.0}),
    (
        "leader-follower",
        ["--n", "6", "--t-final", "4", "--mode", "feedback", "--seed", "1"],
        {"n": 6, "t_final": 4.0, "mode": "feedback"},
    ),
    ("localization", ["--steps", "40", "--seed", "3"], {"steps": 40}),
    (
        "pursuit",
        ["--t-final", "2", "--horizon", "5", "--method", "ltv"],
        {"t_final": 2.0, "horizon": 5, "method": "ltv"},
    ),
    ("avoidance", ["--t-final", "6", "--seed", "4"], {"t_final": 6.0}),
    (
        "large",
        ["--n", "400", "--steps", "6", "--record-every", "2", "--no-progress"],
        {"n": 400, "steps": 6, "record_every": 2},
    ),
]


def _pixels(path):
    return matplotlib.image.imread(path)


@pytest.mark.parametrize("system, flags, given", RUNS, ids=[r[0] for r in RUNS])
def test_run_file_loads_round_trips_and_replots(system, flags, given, tmp_path, capsys):
    """The must-show of issue 13 for each ``distswarm run <system>``."""
    out = tmp_path / system
    assert main(["run", system, *flags, "--out", str(out), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    res = ds.load(out / "run.nc")
    assert isinstance(res, RecordedRun) and res.system == system
    # the parameters round-trip: the dataclass built from the settings, independently
    assert res.params == SYSTEMS[system].from_dict(given)
    assert res.params.to_dict() == SYSTEMS[system].from_dict(res.params.to_dict()).to_dict()
    # the file's dataset is what the loaded run writes again
    assert res.to_dataset().identical(xr.open_dataset(out / "run.nc", engine="h5netcdf").load())
    # check FILE: the same claims (and metrics) as at run time
    assert main(["check", str(out / "run.nc"), "--json"]) == 0
    checked = json.loads(capsys.readouterr().out)
    assert checked["claims"] == summary["claims"]
    if system != "large":  # a large run has no single-run claim
        assert checked["claims"], "a run of this system checks at least one claim"
    if system == "avoidance":  # the summary holds every encounter; run.nc is the first
        summary = {**summary, "metrics": summary["encounters"][0]}
    for key in ("metrics", "leader_metrics", "first", "last", "components"):
        assert checked.get(key) == summary.get(key), key
    # plot FILE: the same figure as at run time, pixel for pixel
    assert main(["plot", str(out / "run.nc"), "--out", str(tmp_path / "re.png")]) == 0
    if system != "large":  # run large draws no figure at run time
        np.testing.assert_array_equal(_pixels(out / "run.png"), _pixels(tmp_path / "re.png"))
    else:
        assert _pixels(tmp_path / "re.png").shape[0] > 100


def test_leader_behaviour_rebuilds_from_the_file(tmp_path):
    """The behaviour (leader, mode, reference) comes back from the file, not its repr."""
    ref = ds.behaviors.Waypoints([[0.0, 0.0], [1.0, 0.5], [2.0, 0.0]], speed=0.1, t0=0.5)
    lf = ds.behaviors.LeaderFollower(r=1.0, s=1.4, leader=2, mode="stubborn", reference=ref)
    x0 = ds.random_connected(6, r=1.0, s=1.4, rng=np.random.default_rng(0))
    res = ds.simulate(lf, x0, t_final=2.0)
    res.save(tmp_path / "lf.nc")
    back = ds.load(tmp_path / "lf.nc").behavior()
    assert type(back) is type(lf) and back.leader == 2 and back.mode == "stubborn"
    for t in (0.0, 0.7, 3.0, 40.0):
        np.testing.assert_array_equal(back.reference.velocity(t), ref.velocity(t))
    np.testing.assert_array_equal(back.control(x0, 1.0), lf.control(x0, 1.0))


class SoftCore(PairPotential):
    """A Lennard-Jones-like law (the user's own potential, as in the issue)."""

    def __init__(self, sigma, cutoff, strength=1.0):
        self.sigma, self.cutoff, self.strength = sigma, cutoff, strength

    def energy(self, d):
        return self.strength * ((self.sigma / d) ** 12 - 2 * (self.sigma / d) ** 6)

    def derivative(self, d):
        return self.strength * (-12 * self.sigma**12 / d**13 + 12 * self.sigma**6 / d**7)


class Renamed(SoftCore):
    """Keeps its argument under another name: it cannot be rebuilt, and says why."""

    def __init__(self, width, cutoff):
        super().__init__(width, cutoff)


def test_users_potential_records_and_rebuilds(tmp_path):
    pot = SoftCore(1.0, 1.6, strength=0.5)
    beh = ds.Behavior(pot)
    x0 = np.array([[0, 0], [1.1, 0], [0.5, 0.9], [1.6, 0.95], [-0.6, 0.9], [0.5, -0.9]], float)
    res = ds.simulate(beh, x0, t_final=1.0, method="discrete", dt=0.01)
    assert res.parameters["behavior"]["args"]["potential"]["type"].endswith(":SoftCore")
    res.save(tmp_path / "lj.nc")
    back = ds.load(tmp_path / "lj.nc")
    assert back.system == "swarm"
    b = back.behavior()
    assert type(b.pair_potential) is SoftCore
    assert (b.pair_potential.sigma, b.pair_potential.strength) == (1.0, 0.5)
    np.testing.assert_array_equal(b.control(x0), beh.control(x0))
    # a potential whose argument cannot be read back: the run still saves, and says why
    bad = ds.simulate(ds.Behavior(Renamed(1.0, 1.6)), x0, t_final=0.1, method="discrete", dt=0.01)
    bad.save(tmp_path / "bad.nc")
    with pytest.raises(SerialisationError, match="Renamed takes 'width' but keeps no attribute"):
        ds.load(tmp_path / "bad.nc").behavior()


@pytest.mark.parametrize(
    "spec, match",
    [
        # loaded modules: their objects are not rebuilt (not Serialisable subclasses)
        (
            {"type": "subprocess:Popen", "args": {"args": ["true"]}},
            "not a distswarm behaviour",
        ),
        ({"type": "os:getcwd", "args": {}}, "os:getcwd is not a distswarm behaviour"),
        ({"type": "this:X", "args": {}}, "distswarm does not import the modules a file names"),
        ({"type": "unittest.__main__:X", "args": {}}, "is not loaded"),
        ({"type": "distswarm.__main__:X", "args": {}}, "is not loaded"),
        ({"type": "__main__:Mine", "args": {}}, r"defined in a script \(__main__\)"),
        ({"type": "no_such_module_x:Y", "args": {}}, "no_such_module_x:Y is not loaded"),
        ({"type": "distswarm.errors:ParameterError", "args": {}}, "not a distswarm behaviour"),
        (
            {"type": "distswarm.behaviors.aggregation:Aggregation", "args": {"r": 1.0}},
            "refused its recorded arguments",
        ),
    ],
)
def test_a_file_cannot_make_distswarm_import_or_call_anything_else(spec, match, capsys):
    import sys

    before = set(sys.modules)
    with pytest.raises(SerialisationError, match=match):
        from_spec(spec)
    module = spec["type"].partition(":")[0]
    if not module.startswith("distswarm"):
        assert module not in set(sys.modules) - before  # never imported on the file's word
    assert capsys.readouterr().out == ""  # no import side effect ran (this: the Zen)


class Variadic(SoftCore):
    def __init__(self, *coeffs, cutoff):
        super().__init__(1.0, cutoff)
        self.coeffs = coeffs


class PositionalOnly(SoftCore):
    def __init__(self, cutoff, /):
        super().__init__(1.0, cutoff)


@pytest.mark.parametrize(
    "pot, match",
    [
        (Variadic(0.0, -1.0, cutoff=1.5), r"Variadic takes \*coeffs, which cannot be read back"),
        (PositionalOnly(1.5), r"takes cutoff \(positional-only\)"),
    ],
)
def test_arguments_that_cannot_be_read_back_are_refused_not_dropped(pot, match, tmp_path):
    with pytest.raises(SerialisationError, match=match):
        to_spec(pot)
    x0 = np.array([[0.0, 0.0], [1.2, 0.0], [0.5, 1.0]])
    res = ds.simulate(ds.Behavior(pot), x0, t_final=0.1, method="discrete", dt=0.01)
    res.save(tmp_path / "v.nc")  # the run saves, and its file says why it cannot rebuild
    with pytest.raises(SerialisationError, match=match):
        ds.load(tmp_path / "v.nc").behavior()


def test_format_1_repr_is_evaluated_only_for_distswarm_classes():
    ns = {"Aggregation": ds.Aggregation}
    assert from_repr("Aggregation(r=1.0, s=1.5)", ns).s == 1.5
    for text in ("__import__('os').getcwd()", "open('x')", "Aggregation(r=1.0, s=len('ab'))"):
        with pytest.raises(SerialisationError, match="cannot rebuild"):
            from_repr(text, ns)


def test_serialised_objects_round_trip_exactly():
    ramp = ds.behaviors.Ramp([0.1, -0.2], t0=1.0, t1=None)
    for obj in (ds.Aggregation(r=0.7, s=0.9), ramp, ds.DistancePotential(1.0, 1.3)):
        spec = json.loads(json.dumps(to_spec(obj)))  # through JSON, as in a file
        back = from_spec(spec)
        assert type(back) is type(obj) and to_spec(back) == to_spec(obj)
    assert from_spec(to_spec(ramp)).peak_speed == np.inf


# -- files of the earlier format (written by distswarm 0.1.0 at 4325bc3, tests/data/v1) -----
V1 = {
    "agg": ("SimulationResult", "aggregation"),
    "lf": ("SimulationResult", "leader-follower"),
    "loc": ("LocalizationResult", "localization"),
    "pur": ("UnicycleResult", "pursuit"),
    "av": ("UnicycleResult", "avoidance"),
    "large": ("LargeRunResult", "large"),
    "nav": ("NavigationRun", "navigation"),
}


@pytest.mark.parametrize("name", V1)
def test_format_1_files_load_plot_and_check(name, tmp_path, capsys):
    path = DATA / "v1" / f"{name}.nc"
    with xr.open_dataset(path, engine="h5netcdf") as raw:
        assert raw.attrs["format"].endswith("/1")
    res = ds.load(path)
    cls, system = V1[name]
    assert type(res).__name__ == cls and res.system == system
    assert main(["plot", str(path), "--out", str(tmp_path / "p.png")]) == 0
    capsys.readouterr()
    assert main(["check", str(path), "--json"]) == 0
    checked = json.loads(capsys.readouterr().out)
    assert checked["system"] == system and checked["status"] == res.status.value
    assert isinstance(checked["claims"], list)


def test_format_1_values_survive():
    lf = ds.load(DATA / "v1" / "lf.nc")
    b = lf.behavior()
    assert (b.leader, b.mode, b.s) == (3, "feedback", 1.5)
    loc = ds.load(DATA / "v1" / "loc.nc")
    assert loc.status is ds.Status.FINAL_TIME and loc.observations.size == 15
    # a format-1 file whose parameters hold every field gives its dataclass back
    assert ds.load(DATA / "v1" / "agg.nc").params == ds.AggregationParams(n=5, t_final=3.0)
    # ... with the fields added since at the value those runs used (the evader's boundary
    # rule was "desired" then; a new run's default is "current"), and its recorded method
    # (the default was "nlp" then)
    old = ds.HijackParams(t_final=1.0, horizon=5, boundary="desired", method="nlp")
    assert ds.load(DATA / "v1" / "pur.nc").params == old
    assert lf.params is None  # format 1 did not record the leader-follower settings
    nav = ds.load(DATA / "v1" / "nav.nc")
    assert nav.status is ds.Status.FINAL_TIME and nav.evader.shape == (21, 2)


def test_a_format_2_file_without_a_field_added_since_reads_as_its_run_used(tmp_path):
    import json

    import xarray as xr

    from distswarm.params import EncounterParams
    from distswarm.sim.encounters import run_encounter

    run_encounter(EncounterParams(t_final=1.0), seed=1).save(tmp_path / "new.nc")
    with xr.open_dataset(tmp_path / "new.nc") as f:
        ds_ = f.load()
    params = json.loads(ds_.attrs["params"])
    assert params.pop("boundary") == "current"
    ds_.attrs["params"] = json.dumps(params)
    ds_.to_netcdf(tmp_path / "old.nc")
    assert ds.load(tmp_path / "old.nc").params.boundary == "desired"
    assert ds.load(tmp_path / "new.nc").params.boundary == "current"


def _write_format(path, fmt):
    xr.Dataset({"x": ("t", np.zeros(2))}, attrs={} if fmt is None else {"format": fmt}).to_netcdf(
        path, engine="h5netcdf"
    )


@pytest.mark.parametrize(
    "fmt, match",
    [
        (
            "distswarm-run/99",
            r"format distswarm-run/99, newer than distswarm .* reads "
            r"\(distswarm-run/1, distswarm-run/2\): upgrade distswarm",
        ),
        (
            "someone-else/1",
            r"not a distswarm run file \(format='someone-else/1'\); distswarm .* "
            r"reads distswarm-run/1-2, distswarm-unicycle/1-2",
        ),
        (None, r"not a distswarm run file \(format=None\)"),
        ("distswarm-run", r"not a distswarm run file \(format='distswarm-run'\)"),
    ],
)
def test_other_formats_and_newer_versions_are_refused(fmt, match, tmp_path):
    _write_format(tmp_path / "f.nc", fmt)
    with pytest.raises(ds.ParameterError, match=match):
        ds.load(tmp_path / "f.nc")


def test_not_netcdf_and_missing_files_are_refused(tmp_path):
    (tmp_path / "x.nc").write_text("x,y\n1,2\n")
    with pytest.raises(ds.ParameterError, match="is not a netCDF-4 run file"):
        ds.load(tmp_path / "x.nc")
    with pytest.raises(ds.ParameterError, match="no such file"):
        ds.load(tmp_path / "none.nc")


def test_a_kind_loader_refuses_another_kind():
    with pytest.raises(
        ds.ParameterError, match="holds a distswarm-unicycle file, not distswarm-run"
    ):
        ds.sim.load(DATA / "v1" / "pur.nc")


def test_every_run_kind_is_in_the_format_table():
    for name in FORMATS:
        assert _reader(name).FORMAT == name
    kinds = set()
    todo = list(RecordedRun.__subclasses__())
    while todo:
        c = todo.pop()
        kinds.add(c)
        todo.extend(c.__subclasses__())
    assert {c.FORMAT for c in kinds if hasattr(c, "FORMAT")} == set(FORMATS)


def _damaged(tmp_path, name, **attrs):
    """A copy of the format-1 aggregation file, its attributes changed."""
    with xr.open_dataset(DATA / "v1" / "agg.nc", engine="h5netcdf") as f:
        ds_ = f.load()
    ds_.attrs.update(attrs)
    path = tmp_path / f"{name}.nc"
    ds_.to_netcdf(path, engine="h5netcdf")
    return path


@pytest.mark.parametrize(
    "attrs, match",
    [
        ({"format": "distswarm-run/²"}, r"not a distswarm run file \(format='distswarm-run/²'\)"),
        ({"format": "distswarm-run/2", "system": "nope", "params": "{}"}, "unknown system 'nope'"),
        ({"status": "exploded"}, r"damaged distswarm-run/1 file: ValueError: 'exploded'"),
        ({"seed": "abc"}, "damaged distswarm-run/1 file: ValueError"),
        ({"parameters": "{bad"}, "damaged distswarm-run/1 file: JSONDecodeError"),
    ],
)
def test_damaged_files_give_a_clear_error(attrs, match, tmp_path):
    path = _damaged(tmp_path, "d", **attrs)
    with pytest.raises(ds.ParameterError, match=match):
        ds.load(path)


def test_a_file_without_its_variables_and_a_folder_give_a_clear_error(tmp_path):
    xr.Dataset({"x": ("t", np.zeros(2))}, attrs={"format": "distswarm-run/2"}).to_netcdf(
        tmp_path / "empty.nc", engine="h5netcdf"
    )
    with pytest.raises(ds.ParameterError, match="damaged distswarm-run/2 file: KeyError"):
        ds.load(tmp_path / "empty.nc")
    with pytest.raises(ds.ParameterError, match="is a folder, not a run file"):
        ds.load(tmp_path)


def test_a_seed_beyond_int64_is_refused_before_the_run(capsys):
    assert main(["run", "aggregation", "--seed", str(2**70), "--n", "5"]) == 2
    assert f"seed must be <= {2**63 - 1}" in capsys.readouterr().err


def test_a_large_run_does_not_resume_from_another_start(tmp_path, capsys):
    argv = ["run", "large", "--n", "300", "--steps", "6", "--record-every", "2"]
    argv += ["--no-progress", "--out", str(tmp_path / "L")]
    assert main([*argv, "--seed", "0"]) == 0
    assert main([*argv, "--seed", "0"]) == 0  # the same start: resumed
    assert "resumed from the checkpoint" in capsys.readouterr().out
    for other in (["--seed", "5"], ["--seed", "0", "--mean-degree", "3"]):
        assert main([*argv, *other]) == 2
        assert "was written with other parameters" in capsys.readouterr().err
    res = ds.load(tmp_path / "L" / "run.nc")
    assert res.seed == 0 and res.params.mean_degree == 6.0


def test_plot_writes_beside_the_file_and_keeps_the_run_figure(tmp_path, capsys):
    out = tmp_path / "a"
    assert main(["run", "aggregation", "--n", "5", "--t-final", "2", "--out", str(out)]) == 0
    before = (out / "run.png").read_bytes()
    assert main(["plot", str(out / "run.nc")]) == 0
    assert (out / "run.plot.png").stat().st_size > 10_000
    assert (out / "run.png").read_bytes() == before
