"""Why a pursuer that reads a random-side evader's side does not capture it more often.

Run from the repository root after installing distswarm:

    python studies/side-reading/check.py [--seeds 25] [--workers 2]

The starts are those of the countermeasures study's random-side point at v_p_max = v_e
(the same seeds, so the same guard poses: ``studies/countermeasures/results.parquet``;
LTV forcing, N = 10, qpOASES, 15 s; held: within 0.05 rad of φ_T over the last 5 s).
Four attackers, each a :class:`~distswarm.pursuit.HijackingPursuer` whose ``read_mode``
differs:

- ``model``: the library's pursuer (the deterministic decision read from the state);
- ``turn``: reads the side from the evader's turn (the sign of its heading change once
  it avoids), held until the evader stops avoiding: what an attacker can observe;
- ``oracle``: told the side the evader drew (its recorded ``side``), an upper bound for
  any side reader;
- and ``model`` against the deterministic evader from the same starts, for reference.

Per run: held or not, how many times the evader's avoidance switched on while the
pursuer was forcing (each switch-on redraws a random-side evader's side; a start with
the evader already avoiding counts) and how many of those found its heading already
inside B_ep (where the side is ignored: it escapes to the arc's nearer end, eq. 3.12 as
read), the forcing steps with the evader avoiding and those in which it steered to the
boundary the deterministic rule picks from the same state, the turn reader's reads and
those that were right, and the share of forcing time the evader was not avoiding (ν =
0). Pooled over the runs of an attacker, and paired on the starts.
"""

from __future__ import annotations

import argparse
import math
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.stats import binomtest

from distswarm.experiments.studies import study_spec
from distswarm.experiments.tasks import TASKS, hijack_start
from distswarm.pursuit import HijackingPursuer
from distswarm.sim.hijack import hijack_metrics, run_hijack

HERE = Path(__file__).resolve().parent
RESULTS = HERE.parents[0] / "countermeasures" / "results.parquet"
SIDES = {-1.0: "cw", 1.0: "ccw"}


class Recording(HijackingPursuer):
    """The library's pursuer, also noting at each forcing step whether the evader steers to
    the boundary the deterministic rule picks from the same state."""

    def __init__(self, evader, *args, **kw):
        super().__init__(0, *args, **kw)
        self.agent, self.agrees = evader, []
        self.nu_prev = self.nu_now = 0.0

    def read_mode(self, t, e, q, v):
        det = super().read_mode(t, e, q, v)
        info = self.agent.info  # the evader acted on this state just before
        # nu_prev: the evader's nu when it made the turn that brought it to this pose
        self.nu_prev, self.nu_now = self.nu_now, info.get("nu", 0.0)
        if self.nu_now == 1.0:
            self.agrees.append(
                det is not None
                and abs(math.remainder(info["target"] - det.target, 2 * math.pi)) < 1e-6
            )
        return self.choose(t, e, q, v, det, info.get("side", 0.0))

    def told(self, t, e, q, v, side):
        return HijackingPursuer.read_mode(self, t, e, q, v, side=side)

    def choose(self, t, e, q, v, det, side):
        return det


class Oracle(Recording):
    """Told the side the evader drew (read off the evader agent after it acted)."""

    def choose(self, t, e, q, v, det, side):
        if det is None or side == 0.0:
            return det
        return self.told(t, e, q, v, SIDES[side]) or det


class TurnReader(Recording):
    """Reads the side off the evader's first turn made while avoiding (the pose the pursuer
    sees carries the evader's turn of the period before, so a turn is read only when the
    evader was avoiding then), and holds it until its model says the evader stopped."""

    def __init__(self, *args, **kw):
        super().__init__(*args, **kw)
        self._heading, self._read, self.reads = None, None, []

    def choose(self, t, e, q, v, det, side):
        prev, self._heading = self._heading, float(e[2])
        if det is None:
            self._read = None
            return det
        if self._read is None and prev is not None and self.nu_prev == 1.0:
            turn = math.remainder(float(e[2]) - prev, 2 * math.pi)
            if abs(turn) > 1e-6:
                self._read = "ccw" if turn > 0 else "cw"
                if side != 0.0:
                    self.reads.append(self._read == SIDES[side])
        if self._read is None:
            return det
        return self.told(t, e, q, v, self._read) or det


ATTACKERS = {"model": Recording, "turn": TurnReader, "oracle": Oracle}


def one(job):
    attacker, policy, seed = job
    spec = study_spec("countermeasures")
    params = {**TASKS["hijack"].defaults, **spec.fixed, "policy": policy, "v_p_max": 1.0}
    run, rng, d, _ = hijack_start(params, seed)
    made = []

    def make(evader, forcing, approach, u0):
        made.append(ATTACKERS[attacker](evader, forcing, approach, u0=u0))
        return made[-1]

    res = run_hijack(run, rng=rng, seed=seed, pursuer=make)
    m = hijack_metrics(res, tolerance=params["tolerance"], hold=params["hold"])
    forcing = res.info["mode"][:, 1] == 1.0
    nu = res.info["nu"][:, 0]
    on = np.flatnonzero(np.diff(np.concatenate([[0.0], nu])) == 1.0)  # step 0 counts
    agrees = made[0].agrees
    reads = getattr(made[0], "reads", [])
    return {
        "attacker": attacker,
        "policy": policy,
        "seed": seed,
        "guard_distance": d,
        "captured": bool(m["captured"]),
        "switch_ons_forcing": int(np.sum(forcing[on])),
        "switch_ons_inside": int(np.sum(forcing[on] & (res.info["inside"][on, 0] == 1))),
        "avoiding_steps": len(agrees),
        "steered_as_rule": int(np.sum(agrees)),
        "reads": len(reads),
        "reads_right": int(np.sum(reads)),
        "free_while_forcing": float(np.mean(nu[forcing] == 0)) if forcing.any() else math.nan,
        "min_distance": m["min_distance"],
        "failed_solves": m["failed_solves"],
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=25)
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    cm = pd.read_parquet(RESULTS)
    rows = cm[(cm.policy == "random-side") & (cm.v_p_max == 1.0)].sort_values("replica")
    seeds = [int(s) for s in rows.seed[: args.seeds]]
    jobs = [(a, "random-side", s) for a in ATTACKERS for s in seeds]
    jobs += [("model", "deterministic", s) for s in seeds]
    with ProcessPoolExecutor(args.workers) as pool:
        out = pd.DataFrame(list(pool.map(one, jobs)))
    out.to_csv(HERE / "runs.csv", index=False)
    sweep = dict(zip(rows.seed.astype(int), rows.captured.astype(bool), strict=True))
    mine = out[(out.attacker == "model") & (out.policy == "random-side")]
    same = sum(sweep[s] == c for s, c in zip(mine.seed, mine.captured, strict=True))
    print(f"model vs random-side agrees with the sweep's rows in {same} of {len(mine)} runs\n")
    print(
        "| attacker | evader | held (95 % Wilson) | switch-ons while forcing, mean (held / lost) "
        "| of them with the heading inside B_ep | avoiding steps steered as the rule "
        "| sides read right | forcing time free (ν = 0), mean (held / lost) | closest |"
    )
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    groups = dict(list(out.groupby(["attacker", "policy"], sort=False)))
    for (a, p), g in groups.items():
        h, n = g[g.captured], g[~g.captured]
        k = int(g.captured.sum())
        ci = binomtest(k, len(g)).proportion_ci(method="wilson")
        reads = int(g.reads.sum())
        read = f"{g.reads_right.sum()} of {reads}" if reads else "-"
        print(
            f"| {a} | {p} | {k} of {len(g)} ({100 * ci.low:.0f}-{100 * ci.high:.0f} %) "
            f"| {h.switch_ons_forcing.mean():.2f} / {n.switch_ons_forcing.mean():.2f} "
            f"| {g.switch_ons_inside.sum() / max(1, g.switch_ons_forcing.sum()):.2f} "
            f"| {g.steered_as_rule.sum() / max(1, g.avoiding_steps.sum()):.3f} | {read} "
            f"| {h.free_while_forcing.mean():.2f} / {n.free_while_forcing.mean():.2f} "
            f"| {g.min_distance.min():.3f} |"
        )
    base = groups[("model", "random-side")].set_index("seed").captured
    print("\nPaired on the starts, against model vs random-side (exact McNemar test):\n")
    for key in [("oracle", "random-side"), ("turn", "random-side"), ("model", "deterministic")]:
        other = groups[key].set_index("seed").captured.loc[base.index]
        gain, loss = int((other & ~base).sum()), int((~other & base).sum())
        p = binomtest(gain, gain + loss).pvalue if gain + loss else 1.0
        print(
            f"- {key[0]} vs {key[1]}: held where model was not {gain}, the reverse {loss}, "
            f"p = {p:.3f}"
        )


if __name__ == "__main__":
    main()
