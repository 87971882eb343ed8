"""Collision localization (thesis Ch. 6): HMM estimators against brute force and hmmlearn."""

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import distswarm as ds
from distswarm.localization import (
    THESIS_WIDTHS,
    CircularTrack,
    CollisionLocalizer,
    CollisionModel,
    HMMFilter,
    circular_error,
    forward_backward,
    forward_filter,
    pmap,
    simulate_microscopic,
    track_transition,
    viterbi,
)
from distswarm.params import LocalizationParams
from distswarm.sim.localization import load_localization, localization_metrics, run_localization
from tolerances import EXACT


def _random_model(rng, M, T, O=2):
    P = rng.random((M, M)) + 0.05
    P /= P.sum(axis=0)
    E = rng.random((T, O, M)) + 0.05
    E /= E.sum(axis=1, keepdims=True)
    prior = rng.random(M)
    prior /= prior.sum()
    obs = rng.integers(O, size=T)
    return P, E, obs, prior


def _paths(P, E, obs, prior):
    """Every path q[0..T] with its joint probability with the observations."""
    M, T = P.shape[0], obs.size
    for path in itertools.product(range(M), repeat=T + 1):
        p = prior[path[0]]
        for k in range(T):
            p *= P[path[k + 1], path[k]] * E[k, obs[k], path[k + 1]]
        yield path, p


def test_forward_filter_equals_brute_force_enumeration():
    P, E, obs, prior = _random_model(np.random.default_rng(0), M=3, T=8)
    beliefs, loglik = forward_filter(P, E, obs, prior, return_loglik=True)
    for k in range(8):  # δ_k needs the paths' first k + 1 observations only
        num = np.zeros(3)
        for path, p in _paths(P, E[: k + 1], obs[: k + 1], prior):
            num[path[k + 1]] += p
        np.testing.assert_allclose(beliefs[k], num / num.sum(), rtol=0, atol=EXACT)
    total = sum(p for _, p in _paths(P, E, obs, prior))
    assert loglik == pytest.approx(np.log(total), abs=EXACT)


def test_smoothing_and_viterbi_equal_brute_force():
    P, E, obs, prior = _random_model(np.random.default_rng(1), M=3, T=7)
    post = np.zeros((7, 3))
    for path, p in _paths(P, E, obs, prior):
        for k in range(7):
            post[k, path[k + 1]] += p
    post /= post.sum(axis=1, keepdims=True)
    np.testing.assert_allclose(forward_backward(P, E, obs, prior), post, atol=EXACT)
    marg = {}  # Viterbi maximises over q[1..T], q[0] summed out
    for path, p in _paths(P, E, obs, prior):
        marg[path[1:]] = marg.get(path[1:], 0.0) + p
    best = max(marg, key=marg.get)
    best_p = marg[best]
    vit = tuple(viterbi(P, E, obs, prior).tolist())
    assert marg[vit] == pytest.approx(best_p, rel=1e-12)


def test_filtered_and_smoothed_equal_hmmlearn_with_constant_emissions():
    hmm = pytest.importorskip("hmmlearn")
    from hmmlearn import _hmmc
    from hmmlearn.hmm import CategoricalHMM

    assert hmm.__version__
    rng = np.random.default_rng(2)
    for M, T in ((2, 40), (4, 60), (6, 25)):
        P, E1, obs, prior = _random_model(rng, M, 1, O=3)
        E = np.repeat(E1, T, axis=0)
        obs = rng.integers(3, size=T)
        start = P @ prior  # our prior is one transition before the first observation
        model = CategoricalHMM(n_components=M, init_params="", params="")
        model.n_features = 3
        model.startprob_ = start
        model.transmat_ = P.T  # hmmlearn is row-stochastic
        model.emissionprob_ = E1[0].T
        _, fwd = _hmmc.forward_log(start, P.T, np.log(E1[0].T[:, obs].T))
        filt = np.exp(fwd - np.logaddexp.reduce(fwd, axis=1, keepdims=True))
        np.testing.assert_allclose(forward_filter(P, E, obs, prior), filt, atol=1e-10)
        _, smoothed = model.score_samples(obs.reshape(-1, 1))
        np.testing.assert_allclose(forward_backward(P, E, obs, prior), smoothed, atol=1e-10)


def test_long_sequences_do_not_underflow():
    model = CollisionModel(
        track_transition(THESIS_WIDTHS, 0.07),
        CircularTrack(THESIS_WIDTHS).areas,
        agents=45,
        collision_area=np.pi * 0.02**2,
    )
    T = 100_000
    q, obs = model.sample(T, rng=np.random.default_rng(3))
    beliefs, loglik = forward_filter(model.P, model.emission(T), obs, model.mu0, return_loglik=True)
    assert np.all(np.isfinite(beliefs)) and beliefs.min() >= 0
    np.testing.assert_allclose(beliefs.sum(axis=1), 1.0, atol=1e-12)
    assert np.isfinite(loglik) and loglik < -1000  # the raw likelihood would be 0.0
    assert np.mean(pmap(beliefs) == q[1:]) > 0.2


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 10_000), st.integers(2, 6), st.integers(1, 30))
def test_beliefs_stay_on_the_simplex(seed, M, T):
    P, E, obs, prior = _random_model(np.random.default_rng(seed), M, T)
    for b in (forward_filter(P, E, obs, prior), forward_backward(P, E, obs, prior)):
        assert b.min() >= 0
        np.testing.assert_allclose(b.sum(axis=1), 1.0, atol=1e-12)


def test_streaming_filter_equals_batch():
    P, E, obs, prior = _random_model(np.random.default_rng(4), M=5, T=30)
    f = HMMFilter(P, prior)
    rows = [f.step(int(o), E[k])[0] for k, o in enumerate(obs)]
    np.testing.assert_allclose(rows, forward_filter(P, E, obs, prior), atol=EXACT)
    _, loglik = forward_filter(P, E, obs, prior, return_loglik=True)
    assert f.loglik == pytest.approx(loglik, abs=1e-10) and f.k == 30


def test_collision_localizer_equals_batch_on_the_model():
    track = CircularTrack(THESIS_WIDTHS)
    model = CollisionModel.for_radius(
        track.transition(0.07), track.areas, agents=45, robot_radius=0.01
    )
    q, obs = model.sample(50, rng=np.random.default_rng(5))
    loc = CollisionLocalizer(model, np.eye(10)[q[0]])
    rows = [loc.step(int(o))[0] for o in obs]
    want = forward_filter(model.P, model.emission(50), obs, np.eye(10)[q[0]])
    np.testing.assert_allclose(rows, want, atol=EXACT)
    with pytest.raises(ds.ParameterError, match="bump reading must be 0 or 1, got 2"):
        loc.step(2)


def test_model_closed_forms():
    w = np.array(THESIS_WIDTHS)
    P = track_transition(w, 0.07)
    np.testing.assert_allclose(np.diag(P), 0.07 / w)
    np.testing.assert_allclose(P.sum(axis=0), 1.0)
    assert P[0, 9] == pytest.approx(1 - 0.07 / 0.28)  # cell M wraps to cell 1
    areas = w * 0.1
    model = CollisionModel(P, areas, agents=45, collision_area=0.002, mu0=np.eye(10)[3])
    mu = model.occupancy(4)
    np.testing.assert_allclose(mu[2], np.linalg.matrix_power(P, 2)[:, 3], atol=EXACT)
    phi = model.collision_probability(4)
    np.testing.assert_allclose(phi, 1 - np.exp(-mu * 45 / areas * 0.002), atol=EXACT)
    E = model.emission(4)
    np.testing.assert_allclose(E[:, 1], phi[1:], atol=EXACT)
    np.testing.assert_allclose(E.sum(axis=1), 1.0, atol=EXACT)


def test_model_sampling_matches_its_probabilities():
    track = CircularTrack(THESIS_WIDTHS)
    model = CollisionModel.for_radius(
        track.transition(0.07), track.areas, agents=45, robot_radius=0.01
    )
    rng = np.random.default_rng(6)
    counts = np.zeros(10)
    bumps, expected, var = 0, 0.0, 0.0
    phi = model.collision_probability(60)
    for _ in range(300):
        q, g = model.sample(60, rng=rng)
        np.add.at(counts, q[60], 1)
        assert set(((q[1:] - q[:-1]) % 10).tolist()) <= {0, 1}  # stay or advance by one
        p = phi[np.arange(1, 61), q[1:]]
        bumps += int(g.sum())
        expected += p.sum()
        var += (p * (1 - p)).sum()
    want = model.occupancy(60)[60] * 300
    assert np.abs(counts - want).max() < 5 * np.sqrt(want.max())  # multinomial, 5σ
    assert abs(bumps - expected) < 5 * np.sqrt(var)


def test_microscopic_bump_rate_agrees_with_poisson_where_the_assumptions_hold():
    """A wide band, small footprints, one cell: the mean field should be close."""
    track = CircularTrack((1.0, 1.0), thickness=1.0)
    P = track_transition(track.w, 0.5)
    r = 0.01
    rng = np.random.default_rng(7)
    run = simulate_microscopic(
        track, P, agents=200, robot_radius=r, steps=4000, rng=rng, mu0=[0.5, 0.5]
    )
    model = CollisionModel.for_radius(P, track.areas, agents=200, robot_radius=r, mu0=[0.5, 0.5])
    # every robot is uniform over the whole ring at every step: N − 1 others in area 2
    want = 1 - (1 - np.pi * (2 * r) ** 2 / 2.0) ** 199
    got = run.observations.mean()
    assert got == pytest.approx(want, abs=4 * np.sqrt(want * (1 - want) / 4000))
    assert model.collision_probability(1)[1, 0] == pytest.approx(want, rel=0.02)
    assert np.all(run.contacts >= run.observations)


def test_microscopic_bump_rate_sees_the_band_clipping():
    """In the thesis' band (h = 0.1, 2r = 0.02) the disc of radius 2r around a robot
    reaches past the band's edges: a uniform robot keeps on average π(2r)² − (4/3)(2r)³/h
    of it (91.5 %). The observed rate matches the rate of that mean area (within 4σ; the
    mean over positions of the rate itself is 0.4σ lower), and the whole disc's rate,
    which eq. (6.2)'s A = π(2r)² assumes, is far outside (about 9σ)."""
    track = CircularTrack((1.0, 1.0), thickness=0.1)
    P = track_transition(track.w, 0.5)
    r, N, T = 0.01, 58, 40_000
    rng = np.random.default_rng(3)
    run = simulate_microscopic(track, P, agents=N, robot_radius=r, steps=T, rng=rng, mu0=[0.5, 0.5])
    area, d = track.length * track.thickness, 2 * r
    kept = np.pi * d**2 - 4 / 3 * d**3 / track.thickness
    exact = 1 - (1 - kept / area) ** (N - 1)  # N − 1 others, uniform over the band
    whole = 1 - (1 - np.pi * d**2 / area) ** (N - 1)
    se = np.sqrt(exact * (1 - exact) / T)
    got = run.observations.mean()
    assert abs(got - exact) < 4 * se
    assert abs(got - whole) > 6 * se  # the test sees the bias it is about


def test_microscopic_start_cells_are_kept_and_checked():
    track = CircularTrack((0.2, 0.3, 0.4), thickness=0.1)
    P = track_transition(track.w, 0.1)
    run = simulate_microscopic(
        track, P, agents=4, robot_radius=0.01, steps=3, rng=1, cells0=[2, 0, 1, 2]
    )
    np.testing.assert_array_equal(run.cells[0], [2, 0, 1, 2])
    for c0 in ([0, 1, 2], [0, 1, 2, 3], [0.0, 1.0, 2.0, 0.0]):
        with pytest.raises(ds.ParameterError, match=r"cells0 must be 4 cells in \[0, 2\]"):
            simulate_microscopic(track, P, agents=4, robot_radius=0.01, steps=3, rng=1, cells0=c0)


def test_run_localization_scores_and_round_trip(tmp_path):
    res = run_localization(LocalizationParams(steps=120), seed=3)
    m = localization_metrics(res)
    q = res.cells[1:]
    assert m["accuracy"] == pytest.approx(np.mean(res.estimate == q))
    assert m["chance"] == 0.1
    loop = [
        min(abs(int(a) - int(b)), 10 - abs(int(a) - int(b)))
        for a, b in zip(res.estimate, q, strict=True)
    ]
    assert m["circular_error"] == pytest.approx(np.mean(loop), abs=0)  # a loop, not the formula
    np.testing.assert_array_equal(circular_error([0, 9, 5], [9, 0, 0], 10), [1, 1, 5])
    res.save(tmp_path / "loc.nc")
    back = load_localization(tmp_path / "loc.nc")
    np.testing.assert_array_equal(back.cells, res.cells)
    np.testing.assert_allclose(back.beliefs, res.beliefs)
    assert back.parameters == res.parameters and back.seed == 3
    again = run_localization(LocalizationParams(steps=120), seed=3)
    np.testing.assert_array_equal(again.observations, res.observations)
    micro = run_localization(
        LocalizationParams(steps=120, measurements="microscopic", start="unknown"), seed=3
    )
    np.testing.assert_allclose(micro.beliefs.sum(axis=1), 1.0)


@pytest.mark.parametrize(
    "call, match",
    [
        (lambda: track_transition(THESIS_WIDTHS, 0.1), r"epsilon / widths\[4\] = 0.1 / 0.09"),
        (lambda: track_transition([0.2], 0.07), "M >= 2"),
        (lambda: track_transition([0.2, -1.0], 0.07), r"widths\[1\]=-1.0"),
        (
            lambda: forward_filter(
                [[0.5, 0.5], [0.4, 0.5]], np.ones((1, 2, 2)) / 2, [0], [0.5, 0.5]
            ),
            "column 0 sums to 0.9",
        ),
        (lambda: forward_filter([[1.0]], np.ones((1, 2, 1)), [0], [1.0]), "M >= 2"),
        (
            lambda: forward_filter(np.eye(2), np.ones((2, 2, 2)) / 2, [0, 2], [0.5, 0.5]),
            r"observations\[1\]=2",
        ),
        (
            lambda: forward_filter(np.eye(2), np.ones((2, 2, 2)) / 2, [0, 0.5], [0.5, 0.5]),
            "must be integers",
        ),
        (
            lambda: forward_filter(np.eye(2), np.ones((2, 2, 2)) / 2, [0, 1], [0.7, 0.7]),
            "prior must sum to 1",
        ),
        (lambda: LocalizationParams(measurements="guess"), "measurements must be one of"),
        (lambda: LocalizationParams(agents=0), "agents must be >= 1"),
    ],
)
def test_bad_input_names_the_value(call, match):
    with pytest.raises(ds.ParameterError, match=match):
        call()


def test_cli_run_localization_and_task(tmp_path, capsys):
    import json

    from distswarm.cli import main
    from distswarm.experiments.tasks import TASKS

    out = tmp_path / "loc"
    assert main(["run", "localization", "--steps", "80", "--seed", "4", "--out", str(out)]) == 0
    assert "PMAP accuracy" in capsys.readouterr().out
    summary = json.loads((out / "summary.json").read_text())
    res = load_localization(out / "run.nc")
    assert summary["metrics"] == localization_metrics(res)
    assert (out / "run.png").stat().st_size > 1000
    kind = TASKS["localization"]
    row = kind.func({**kind.defaults, "steps": 80}, 4)
    assert list(row) == list(kind.columns)
    assert row["accuracy"] == summary["metrics"]["accuracy"]  # the task replays the CLI run
    assert main(["run", "localization", "--epsilon", "0.5"]) == 2
    assert "epsilon must be <= min(widths) = 0.09" in capsys.readouterr().err
