"""The thesis claims as checks that can fail (issue 18, item 2): each holds on the
scenario's own run and fails on the mutation it is there to catch."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from distswarm.behaviors import Aggregation, LeaderFollower
from distswarm.behaviors.references import Step
from distswarm.scenarios import get_scenario, run_scenario
from distswarm.scenarios.claims import CHECKS, RETIRED, _degree_claim, check_claims, group_claims


def _check(name, res, sc, beh):
    from distswarm.scenarios import claims as mod

    try:
        return CHECKS[name](res, sc, beh)
    finally:
        mod._SERIES.pop(id(res), None)


def _leader(beh, **kw):
    """The leader-follower behaviour ``beh`` with some of its arguments changed."""
    args = dict(
        r=beh.r,
        s=beh.s,
        leader=beh.leader,
        mode=beh.mode,
        reference=beh.reference,
        isolated=beh.isolated,
    )
    return LeaderFollower(**{**args, **kw})


def _drifted(res, agent: int, rate: float):
    """The same record with one agent drifting at ``rate`` along x: a law whose forces do
    not cancel."""
    pos = res.positions.copy()
    pos[:, agent, 0] += rate * (res.times - res.times[0])
    return dataclasses.replace(res, positions=pos)


@pytest.fixture(scope="module")
def mixed():
    sc = get_scenario("eq5.3-mixed")
    res, _, beh = run_scenario(sc)
    return sc, res, beh


@pytest.fixture(scope="module")
def feedback():
    sc = get_scenario("fig5.4")
    res, _, beh = run_scenario(sc)
    return sc, res, beh


def test_eq_5_3_is_the_recorded_centroid_against_the_references_integral(mixed):
    sc, res, beh = mixed
    assert _check("centroid_mixed", res, sc, beh).holds
    # a follower that drifts at 1e-4 r per unit time moves the centroid off u_ref / n
    assert not _check("centroid_mixed", _drifted(res, 1, 1e-4), sc, beh).holds
    # the run against a reference 1 % faster than the one its leader followed
    fast = _leader(beh, reference=Step(1.01 * beh.reference.v, t0=beh.reference.t0))
    assert not _check("centroid_mixed", res, sc, fast).holds


def test_eq_5_7_is_the_recorded_centroid_against_the_leaders_terms(feedback):
    sc, res, beh = feedback
    c = _check("centroid_leader", res, sc, beh)
    assert c.holds and 0 < c.value <= 1
    assert not _check("centroid_leader", _drifted(res, 2, 1e-3), sc, beh).holds


def test_the_speed_claim_fails_for_a_leader_that_ignores_its_neighbours(feedback, monkeypatch):
    sc, res, beh = feedback
    c = _check("speed_adapted", res, sc, beh)
    assert c.holds and c.value < 0.75
    # the feedback leader's law with ψ dropped: it runs at u_ref whatever its neighbours do
    monkeypatch.setattr(
        LeaderFollower,
        "leader_velocity",
        lambda self, protocol, position, neighbours, t: np.array(self.reference.velocity(t)),
    )
    bad, _, _ = run_scenario(sc)
    c = _check("speed_adapted", bad, sc, beh)
    assert not c.holds and c.value == pytest.approx(1.0, rel=1e-6)
    # a speed the study did not bound: no claim
    slow = _leader(beh, reference=Step(0.5 * beh.reference.v, t0=beh.reference.t0))
    assert _check("speed_adapted", res, sc, slow) is None


def test_eq_4_16_uses_an_independent_gradient_and_fails_off_equilibrium():
    from distswarm.scenarios.registry import scenario_setup
    from distswarm.sim.runner import simulate

    sc = get_scenario("fig4.4b")
    res, _, beh = run_scenario(sc)
    assert _check("equilibrium", res, sc, beh).holds
    # stopped early: not at a critical point
    short = dataclasses.replace(sc, t_final=1.0)
    b, x0 = scenario_setup(short)
    early = simulate(b, x0, method=sc.method, t_final=1.0, tol=sc.tol)
    assert not _check("equilibrium", early, sc, beh).holds
    # a law that flows to another potential's critical point (r 2 % too long) stops
    # where its own field vanishes: the thesis' potential is not stationary there
    wrong = Aggregation(r=1.02 * beh.r, s=beh.s)
    other = simulate(wrong, x0, method=sc.method, t_final=sc.t_final, tol=sc.tol)
    assert other.status.value == "converged"
    assert not _check("equilibrium", other, sc, beh).holds


def test_corollary_1_only_on_zero_potential_runs_and_names_the_lattice():
    sc = get_scenario("cor1-hexagon")
    res, claims, beh = run_scenario(sc)
    c = _check("edge_count", res, sc, beh)
    assert not c.holds and "triangular lattice" in c.measured  # m = 12 > 2n − 3 = 11
    sc = get_scenario("fig4.4c")  # φ* = 0.11: Corollary 1 says nothing
    res, claims, beh = run_scenario(sc)
    assert _check("edge_count", res, sc, beh) is None
    assert all(c.reference != "Corollary 1" for c in claims)


@pytest.mark.slow
def test_the_degree_claim_is_over_starts_and_can_fail(monkeypatch):
    import distswarm.scenarios.registry as registry

    scs = [get_scenario(n) for n in ("fig4.4a", "fig4.4b", "fig4.4d")]
    c = group_claims("fig4.4", [(sc, None, None) for sc in scs])[0]
    assert c.holds and "over 30 starts per s/r" in c.measured
    assert group_claims("fig4.4", [(scs[0], None, None)]) == []  # one s/r: no claim
    # a world where s does not change the swarm (every run at s/r = 1.2): slope 0
    setup = registry.scenario_setup
    monkeypatch.setattr(
        registry, "scenario_setup", lambda sc: setup(dataclasses.replace(sc, s_over_r=1.2))
    )
    flat = _degree_claim(scs, 8)
    assert not flat.holds and flat.value == pytest.approx(0.0, abs=1e-9)


def test_retired_checks_in_old_files_are_skipped(feedback):
    sc, res, beh = feedback
    old = dataclasses.replace(sc, claims=(*sc.claims, "psi_range"))
    assert "psi_range" in RETIRED
    assert [c.claim for c in check_claims(res, old, beh)] == [
        c.claim for c in check_claims(res, sc, beh)
    ]


def test_the_controllability_rows_say_they_are_ours():
    from distswarm.scenarios.registry import scenario_setup
    from distswarm.sim.runner import simulate

    sc = get_scenario("fig5.2a")
    b, x0 = scenario_setup(sc)
    res = simulate(b, x0, method=sc.method, t_final=0.5, tol=sc.tol)
    c = _check("controllability", res, sc, b)
    assert c.reference.startswith("distswarm's extension") and "§5.2 makes no such" in c.reference


def test_theorem_4_hessian_is_minus_the_fields_jacobian(rng):
    """The closed-form Hessian against central differences of the library's own field."""
    from distswarm.graphs.proximity import proximity_edges
    from distswarm.scenarios.claims import _potential_hessian

    agg = Aggregation(r=1.0, s=1.5)
    x = rng.uniform(0, 2.5, (7, 2))
    e = proximity_edges(x, agg.s)
    H = _potential_hessian(x, e, agg.r)
    h = 1e-6
    J = np.empty_like(H)
    for k in range(x.size):
        up, down = x.copy().ravel(), x.copy().ravel()
        up[k] += h
        down[k] -= h
        J[:, k] = (agg.field(up.reshape(-1, 2), e) - agg.field(down.reshape(-1, 2), e)).ravel() / (
            2 * h
        )
    np.testing.assert_allclose(-J, H, atol=1e-7)
    np.testing.assert_allclose(H, H.T, atol=0)


def test_theorem_4_claims_hold_on_the_run_and_fail_on_their_mutations():
    from types import SimpleNamespace

    sc = get_scenario("fig4.7-n6")
    res, _, beh = run_scenario(sc)
    assert _check("theorem4_dynamics", res, sc, beh).holds
    assert _check("theorem4_spectrum", res, sc, beh).holds
    # the record played 1 % slow (a gain 1 % off): Δδ is not what −A Aᵀδ integrates to
    slow = dataclasses.replace(res, times=1.01 * res.times)
    assert not _check("theorem4_dynamics", slow, sc, beh).holds
    # a compressed pair, each agent with a third at exactly r: H has a negative eigenvalue
    x = np.array([[0.0, 0.0], [0.5, 0.0], [0.25, 0.968246]])
    e = np.array([[0, 1], [0, 2], [1, 2]])
    fake = SimpleNamespace(final_positions=x, final_edges=e, parameters={"tol": 1e-6})
    c = _check("theorem4_spectrum", fake, sc, beh)
    assert not c.holds and c.value < 0
