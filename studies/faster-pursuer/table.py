"""The nine guard-set starts of issue 14 at pursuer top speeds 1.0, 1.2 and 1.5 v_e.

Run from the repository root after installing distswarm:

    python studies/faster-pursuer/table.py

(against an older checkout: ``PYTHONPATH=/path/to/old/src python ...``). Starts: poses of
the guard set C at distance 2, 3, 4 R_pz × relative heading 2.3, 2.64, 3.0 rad; the pursuer
starts at min(0.8, v_p_max); LTV forcing MPC, N = 10, qpOASES, 15 s. Held: the evader's
heading within 0.05 rad of φ_T = 1.25 over the last 5 s. The same runs as the test
``test_nine_guard_set_starts_a_faster_pursuer_does_no_worse``.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

from distswarm.records import EventKind
from distswarm.sim.hijack import hijack_metrics, run_hijack

# the nine starts and their settings are the test suite's (one definition)
sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "tests"))
from evader_oracle import NINE_STARTS, nine_start_params


def main() -> None:
    print(
        "| v_p_max / v_e | held at φ_T | failed solves | backup manoeuvres | closest (R_pz) "
        "| not held (distance, heading): final error |"
    )
    print("| --- | --- | --- | --- | --- | --- |")
    for ratio in (1.0, 1.2, 1.5):
        held = failed = backups = 0
        closest, missed = math.inf, []
        for d, h in NINE_STARTS:
            res = run_hijack(nine_start_params(ratio, d, h))
            m = hijack_metrics(res, tolerance=0.05, hold=5.0)
            held += m["captured"]
            if not m["captured"]:
                missed.append(f"({d:g}, {h:g}): {m['final_heading_error']:.2g} rad")
            failed += m["failed_solves"]
            backups += len(res.events_of(EventKind.BACKUP)) if hasattr(EventKind, "BACKUP") else 0
            closest = min(closest, m["min_distance"])
        print(
            f"| {ratio:g} | {held} of 9 | {failed} | {backups} | {closest:.3f} "
            f"| {'; '.join(missed) or '-'} |",
            flush=True,
        )


if __name__ == "__main__":
    main()
