"""The evader's safety filter checked from outside (issue 14): turns through B_ep, time inside.

Run from the repository root after installing distswarm:

    python studies/evader-turns/check.py [--encounters 1000]

Against an older checkout (for the "before" column), put its ``src`` first on the path:
``PYTHONPATH=/path/to/old/src python studies/evader-turns/check.py``; options the old
code does not have (the boundary rule, the feedforward) are then reported as absent.

1. One-step turns: 4,000 random geometries of ``tests/evader_oracle.py``
   (1-3 intruders within 6 R_pz on each axis and at least 1.5 R_pz away, at
   0.3-0.95 v_e; the evader's heading at least 1° outside B_ep; gain 5, no
   turn-rate limit, Δt = 0.1). B_ep by brute force: the closest approach of
   straight-line relative motion on 3,600 sampled headings, for the evader's
   own cone radius 1.05 R_pz. A turn counts as through B_ep when it sweeps a
   sampled heading blocked with both of its sampled neighbours.
2. Encounters: the same 1,000 encounters as the test suite's
   ``test_no_turn_through_b_ep_in_1000_encounters_of_mixed_traffic`` draws (1-3
   intruders from ``random_encounter``, each straight, turning at a constant
   rate or changing turn rate and speed every second), once per evader variant.
   Every period checked against brute-force B_ep at R_pz and at 1.05 R_pz
   (``evader_oracle.encounter_steps``): turns through it, and the share of the
   avoiding records with the heading inside it after the first period of each
   avoiding stretch; the closest approach to straight and to manoeuvring traffic.
"""

from __future__ import annotations

import argparse
import dataclasses
import inspect
import math
import sys
from pathlib import Path

import numpy as np

from distswarm.avoidance.encounters import random_encounter
from distswarm.avoidance.evader import CollisionAvoidance
from distswarm.sim.unicycle import simulate_unicycles

# the brute-force B_ep, the one-step turns and the traffic are the test suite's (one oracle)
sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "tests"))
from evader_oracle import encounter_steps, mixed_traffic, one_step_turns

FIELDS = {f.name for f in dataclasses.fields(CollisionAvoidance)}
HAS_RULE = "boundary" in inspect.signature(random_encounter).parameters


def encounters(n, *, boundary=None, feedforward=None):
    """Totals over ``n`` encounters of mixed traffic (the test's draws, one variant)."""
    rng = np.random.default_rng(5)
    tot = {R: dict(turns=0, through=0, avoiding_late=0, inside_late=0) for R in (1.0, 1.05)}
    closest = {"straight": math.inf, "manoeuvring": math.inf}
    for _ in range(n):
        kw = {"boundary": boundary} if HAS_RULE and boundary else {}
        p0, ctrls, sp = random_encounter(rng=rng, intruders=int(rng.integers(1, 4)), **kw)
        if feedforward is not None and "feedforward" in FIELDS:
            ctrls[0].avoidance = dataclasses.replace(ctrls[0].avoidance, feedforward=feedforward)
        kinds = mixed_traffic(rng, ctrls, sp)
        res = simulate_unicycles(
            p0, ctrls, dt=0.1, t_final=24.0, R_pz=1.0, speeds0=sp, rng=rng, stop_when_done=False
        )
        for R, acc in tot.items():
            c = encounter_steps(res, R)
            for k in acc:
                acc[k] += c[k]
        P = res.poses
        d = float(np.hypot(*(P[:, 1:, :2] - P[:, :1, :2]).transpose(2, 0, 1)).min())
        key = "manoeuvring" if kinds.any() else "straight"
        closest[key] = min(closest[key], d)
    return tot, closest


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--encounters", type=int, default=1000)
    ap.add_argument("--turns", type=int, default=4000)
    ap.add_argument(
        "--variants",
        nargs="*",
        help="evader variants RULE:FEEDFORWARD to run, e.g. current:1 desired:0 (default: all)",
    )
    ap.add_argument("--no-turns", action="store_true", help="skip the one-step turns")
    a = ap.parse_args()
    variants = [{}]
    if "boundary" in FIELDS:
        variants = [{"boundary": "desired"}, {"boundary": "current"}]
    for kw in [] if a.no_turns else variants:
        n, c, _ = one_step_turns(0, a.turns, **kw)
        print(f"one-step turns, {kw or 'the old default'}: {c} of {n} through B_ep")
    if "feedforward" in FIELDS:
        evaders = [(r, f) for r in ("current", "desired") for f in (False, True)]
    elif HAS_RULE:
        evaders = [(r, None) for r in ("current", "desired")]
    else:
        evaders = [(None, None)]
    if a.variants:
        wanted = [(r, bool(int(f))) for r, f in (v.split(":") for v in a.variants)]
        evaders = [e for e in evaders if e in wanted]
    print(
        "| boundary rule | feedforward | turns through B_ep at R_pz | at 1.05 R_pz "
        "| inside B_ep at R_pz (after the first period) | at 1.05 R_pz "
        "| closest: straight traffic | manoeuvring traffic |"
    )
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for rule, ff in evaders:
        tot, closest = encounters(a.encounters, boundary=rule, feedforward=ff)
        t1, t2 = tot[1.0], tot[1.05]
        print(
            f"| {rule or 'old default'} | {'absent' if ff is None else ff} "
            f"| {t1['through']} of {t1['turns']} | {t2['through']} of {t2['turns']} "
            f"| {t1['inside_late'] / t1['avoiding_late']:.1%} "
            f"| {t2['inside_late'] / t2['avoiding_late']:.1%} "
            f"| {closest['straight']:.3f} | {closest['manoeuvring']:.3f} |",
            flush=True,
        )


if __name__ == "__main__":
    main()
