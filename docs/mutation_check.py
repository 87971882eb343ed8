"""The mutation check (issue 18, item 4): break each chapter's core law and show that a
claim of that chapter then fails.

    python docs/mutation_check.py          # writes docs/mutations.md

Each mutation flips a sign or drops a term in one law, in process (the same run
functions `distswarm reproduce` and `distswarm run` use), runs that chapter's scenario
and checks its claims, unmutated and mutated. A claim system that no mutation can break
checks nothing; this table shows that each chapter's claims catch at least one.
``tests/test_mutations.py`` asserts it (about 5 s).
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent


@dataclass(frozen=True)
class Mutation:
    chapter: str
    law: str
    change: str
    patch: Callable  #: a context manager factory that applies the mutation
    claims: Callable  #: () -> list of (claim text, holds)


@contextlib.contextmanager
def _patched(obj, name, value):
    old = obj.__dict__[name]
    setattr(obj, name, value)
    try:
        yield
    finally:
        setattr(obj, name, old)


# -- Ch. 4: the aggregation protocol, eq. (4.6) ------------------------------------------


def _ch4_patch():
    import warnings

    from distswarm.potentials import DistancePotential

    stack = contextlib.ExitStack()
    # k(d) = φ'(d)/d = d − r: the field of R(x)ᵀδ (eq. 4.2) for A(x)ᵀδ (eq. 4.3)
    stack.enter_context(_patched(DistancePotential, "derivative", lambda self, d: (d - self.r) * d))
    stack.enter_context(_patched(DistancePotential, "compiled_gain", None))  # the NumPy path
    stack.enter_context(warnings.catch_warnings())
    warnings.simplefilter("ignore")
    return stack


def _ch4_claims():
    import dataclasses

    from distswarm.scenarios import get_scenario, run_scenario

    sc = dataclasses.replace(get_scenario("fig4.7-n6"), t_final=20.0)
    _, claims, _ = run_scenario(sc)
    return [(c.claim, c.holds) for c in claims]


# -- Ch. 5: the mixed-input leader, eq. (5.2) --------------------------------------------


def _ch5_patch():
    from distswarm.behaviors.leader import LeaderFollower

    def dropped(self, protocol, position, neighbour_positions, t):
        return np.array(self.reference.velocity(t), dtype=np.float64)  # no −(Aᵀδ)_ℓ term

    return _patched(LeaderFollower, "leader_velocity", dropped)


def _ch5_claims():
    import dataclasses

    from distswarm.scenarios import get_scenario, run_scenario

    sc = dataclasses.replace(get_scenario("eq5.3-mixed"), t_final=20.0)
    _, claims, _ = run_scenario(sc)
    return [(c.claim, c.holds) for c in claims]


# -- Ch. 3: the evader's turn into its gap, eq. (3.12) ----------------------------------


def _ch3_patch():
    import distswarm.avoidance.evader as ev

    orig = ev.gap_turn
    return _patched(ev, "gap_turn", lambda arcs, phi, target: -orig(arcs, phi, target))


def _ch3_claims():
    from distswarm.params import EncounterParams
    from distswarm.scenarios.recorded import run_claims
    from distswarm.sim.encounters import run_encounter

    out = []
    for seed in range(3):
        res = run_encounter(EncounterParams(), seed=seed)
        out += [(f"seed {seed}: {c.claim}", c.holds) for c in run_claims(res)]
    return out


# -- Ch. 6: the collision filter, eq. (6.8) ----------------------------------------------


def _ch6_patch():
    import distswarm.sim.localization as loc

    orig = loc.forward_filter

    def swapped(P, G, obs, prior):  # the bump sensor read the wrong way: G's rows swapped
        return orig(P, G[:, ::-1], obs, prior)

    return _patched(loc, "forward_filter", swapped)


def _ch6_claims():
    from distswarm.params import LocalizationParams
    from distswarm.scenarios.localization import single_run_claim
    from distswarm.sim.localization import run_localization

    out = []
    for seed in range(3):
        res = run_localization(LocalizationParams(start="unknown"), seed=seed)
        c = single_run_claim(res, "fig6.3", seed)
        out.append((f"seed {seed}: {c.claim}", c.holds))
    return out


# -- Ch. 2: consensus, eq. (2.7) ----------------------------------------------------------


def _ch2_patch():
    from distswarm.behaviors.consensus import Consensus

    def lopsided(self, x, edges, t=0.0):  # i moves towards j, j not towards i
        u = np.zeros_like(x)
        np.add.at(u, edges[:, 0], x[edges[:, 1]] - x[edges[:, 0]])
        return u

    return _patched(Consensus, "field", lopsided)


def _ch2_claims():
    from distswarm.params import ConsensusParams
    from distswarm.scenarios.baselines import baseline_claims
    from distswarm.sim.baselines import run_consensus

    res = run_consensus(ConsensusParams(), seed=0)
    return [(c.claim, c.holds) for c in baseline_claims(res)]


MUTATIONS = (
    Mutation(
        "Ch. 4",
        "aggregation, eq. (4.6)",
        "the edge vectors' normalisation 1/‖z_k‖ dropped",
        _ch4_patch,
        _ch4_claims,
    ),
    Mutation(
        "Ch. 5",
        "mixed-input leader, eq. (5.2)",
        "the leader's own protocol term dropped",
        _ch5_patch,
        _ch5_claims,
    ),
    Mutation(
        "Ch. 3",
        "the evader's turn into its gap, eq. (3.12)",
        "the turn's sign flipped",
        _ch3_patch,
        _ch3_claims,
    ),
    Mutation(
        "Ch. 6",
        "the collision filter, eq. (6.8)",
        "the bump likelihood's rows swapped (a bump read as none)",
        _ch6_patch,
        _ch6_claims,
    ),
    Mutation(
        "Ch. 2",
        "consensus, eq. (2.7)",
        "one side of each edge's term dropped",
        _ch2_patch,
        _ch2_claims,
    ),
)


def check(mutation: Mutation) -> dict:
    """The mutation's claims unmutated and mutated: ``caught`` lists the claims that hold
    unmutated and fail mutated."""
    clean = mutation.claims()
    with mutation.patch():
        broken = mutation.claims()
    held = {c for c, ok in clean if ok}
    caught = [c for c, ok in broken if not ok and c in held]
    return {
        "chapter": mutation.chapter,
        "law": mutation.law,
        "change": mutation.change,
        "clean": f"{sum(ok for _, ok in clean)} of {len(clean)} hold",
        "mutated": f"{sum(ok for _, ok in broken)} of {len(broken)} hold",
        "caught": caught,
    }


def main() -> None:
    rows = [check(m) for m in MUTATIONS]
    lines = [
        "# The mutation check",
        "",
        "Generated by `python docs/mutation_check.py`: each chapter's core law broken in",
        "process, its claims checked before and after. *Caught by* lists the claims that",
        "hold on the law and fail on the mutation.",
        "",
        "| chapter | law | mutation | claims, law | claims, mutated | caught by |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for r in rows:
        caught = "; ".join(r["caught"]) or "**nothing**"
        lines.append(
            f"| {r['chapter']} | {r['law']} | {r['change']} | {r['clean']} | {r['mutated']} "
            f"| {caught} |"
        )
        print(r["chapter"], r["mutated"], len(r["caught"]), "caught", flush=True)
    (HERE / "mutations.md").write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
