"""A short run of every kind distswarm records, for the animation and viewer tests."""

from __future__ import annotations

import numpy as np

import distswarm as ds


def run_kinds(*, pursuit: bool = False) -> dict:
    """A short run of every kind (a pursuit run, with its MPC, only when asked)."""
    from distswarm.params import (
        EncounterParams,
        FlockingParams,
        GuidanceParams,
        LocalizationParams,
        TrackGuidanceParams,
        VicsekParams,
    )
    from distswarm.sim.baselines import run_flocking, run_guidance, run_track_guidance, run_vicsek
    from distswarm.sim.encounters import run_encounter
    from distswarm.sim.large import simulate_large, uniform_start
    from distswarm.sim.localization import run_localization
    from distswarm.sim.navigation import run_navigation

    x0 = ds.random_connected(8, r=1.0, s=1.2, rng=np.random.default_rng(0))
    agg = ds.Aggregation(r=1.0, s=1.2)
    from distswarm.behaviors.references import Step

    stubborn = ds.LeaderFollower(
        r=1.0, s=1.2, leader=2, mode="stubborn", reference=Step([0.3, 0.1], t0=0.5)
    )
    runs = {
        "swarm": ds.simulate(agg, x0, t_final=5.0),
        "leader": ds.simulate(stubborn, x0, t_final=4.0),
        "large": simulate_large(
            agg, uniform_start(3000, s=1.2, rng=1), dt=0.05, steps=20, positions_every=1
        ),
        "unicycle": run_encounter(EncounterParams(t_final=5.0), seed=1),
        "localization": run_localization(LocalizationParams(steps=12), seed=1),
        "navigation": run_navigation(
            q_e0=[0.0, 0.0],
            q_p0=[-2.0, 1.0],
            q_G=[10.0, 0.0],
            target_center=[5.0, 3.0],
            target_radius=1.0,
            steps=30,
        ),
        "vicsek": run_vicsek(VicsekParams(n=50, steps=30, record_every=5), seed=1),
        "flocking": run_flocking(FlockingParams(n=8, t_final=1.0), seed=1),
        "guidance": run_guidance(GuidanceParams(agents=300, steps=40), seed=1),
        "track-guidance": run_track_guidance(TrackGuidanceParams(agents=20, steps=30), seed=1),
    }
    if pursuit:
        from distswarm.params import HijackParams
        from distswarm.sim.hijack import run_hijack

        runs["pursuit"] = run_hijack(HijackParams(t_final=3.0), seed=0)
    return runs


def save_kinds(runs: dict, folder):
    """Save each run as ``<name>.nc`` in ``folder``, and ``truncated.nc``: the first third of
    the swarm run's file (a file the loaders must refuse with a message)."""
    for name, res in runs.items():
        res.save(folder / f"{name}.nc")
    raw = (folder / "swarm.nc").read_bytes()
    (folder / "truncated.nc").write_bytes(raw[: len(raw) // 3])
    return raw
