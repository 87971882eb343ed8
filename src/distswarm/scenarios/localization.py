"""The Ch. 6 scenario (Figs. 6.2-6.3) and its claims, measured over many seeds."""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from ..params import LocalizationParams
from ..sim.localization import localization_metrics, run_localization
from .claims import Claim

__all__ = [
    "LOCALIZATION_SCENARIOS",
    "LocalizationScenario",
    "run_localization_scenario",
    "single_run_claim",
]


@dataclass(frozen=True)
class LocalizationScenario:
    """A localization run of thesis §6.3.1, and the seeds its claims are measured on.

    The figure shows seed ``seed``; the claims use seeds ``0 .. seeds − 1``.

    Parameters
    ----------
    name : str
        Registry key, e.g. ``"fig6.3"``.
    group : str
        The figure it belongs to (figures and group claims are per group).
    reference : str
        Thesis section / figure / equations.
    title : str
        One line for plots and tables.
    measurements : {"model", "microscopic"}
        Bumps sampled from the mean-field model, or from simulated robots.
    start : {"known", "unknown"}
        The filter's prior: the true start cell, or uniform.
    agents : int
        Number of robots N, the observed one included, >= 1.
    epsilon : float
        The chain's ``P(i, i) = epsilon / w_i``, > 0.
    steps : int
        Iterations T, >= 1.
    robot_radius : float
        Footprint radius r (length), > 0: the collision area is ``π (2r)²``.
    thickness : float
        The track's band thickness (length), > 0.
    seed : int
        The seed of the figure's run.
    seeds : int
        How many seeds (``0 .. seeds − 1``) the claims are measured over.
    behavior : str
        The kind of scenario ``distswarm reproduce`` dispatches on (``"localization"``).
    notes : str
        Choices the thesis leaves open.
    """

    name: str
    group: str
    reference: str
    title: str
    measurements: str = "model"
    start: str = "known"
    agents: int = 45
    epsilon: float = 0.07
    steps: int = 300
    robot_radius: float = 0.01
    thickness: float = 0.1
    seed: int = 0
    seeds: int = 200
    behavior: str = "localization"
    notes: str = ""

    def as_dict(self) -> dict:
        """The scenario as a JSON-ready dict.

        Returns
        -------
        dict
            Every field by name.
        """
        return asdict(self)

    def run(self, seed: int | None = None):
        """One run of the scenario (:func:`~distswarm.sim.localization.run_localization`).

        Parameters
        ----------
        seed : int, optional
            The run's seed (default the scenario's ``seed``, the figure's run).

        Returns
        -------
        LocalizationResult
            The run, with the scenario's parameters.
        """
        params = LocalizationParams(
            epsilon=self.epsilon,
            agents=self.agents,
            steps=self.steps,
            robot_radius=self.robot_radius,
            thickness=self.thickness,
            measurements=self.measurements,
            start=self.start,
        )
        return run_localization(params, seed=self.seed if seed is None else seed)


_NOTE = (
    "The thesis gives the widths, ε = 0.07, 45 agents and 300 iterations, but no footprint, "
    "track thickness, collision area or initial occupancy: r = 0.01, thickness 0.1 (cell "
    "area w_j · 0.1), A = π(2r)², μ[0] uniform, the robot's own start drawn from μ[0] and "
    "known to the filter are our choice."
)

LOCALIZATION_SCENARIOS = {
    sc.name: sc
    for sc in (
        LocalizationScenario(
            "fig6.3",
            "fig6.3",
            "§6.3.1, Figs. 6.2-6.3",
            "bumps sampled from the model",
            notes=_NOTE,
        ),
        LocalizationScenario(
            "fig6.3-microscopic",
            "fig6.3",
            "§6.2-6.3.1 (mean-field test)",
            "bumps from a microscopic simulation",
            measurements="microscopic",
            notes=_NOTE + " Bumps are real footprint overlaps of 45 simulated robots.",
        ),
    )
}


def _seed_claims(sc: LocalizationScenario) -> list[Claim]:
    rows = [localization_metrics(sc.run(seed)) for seed in range(sc.seeds)]
    acc = np.array([r["accuracy"] for r in rows])
    pri = np.array([r["prior_accuracy"] for r in rows])
    diff = acc - pri
    lo = diff.mean() - 1.96 * diff.std(ddof=1) / np.sqrt(diff.size)
    err = np.array([r["circular_error"] for r in rows])
    out = [
        Claim(
            sc.name,
            "§6.3.1, Fig. 6.3",
            "the PMAP estimate from bumps tracks the true cell better than the prior alone",
            f"over {sc.seeds} seeds: accuracy {acc.mean():.3f} ± {acc.std(ddof=1):.3f} "
            f"(mean ± std), prior alone {pri.mean():.3f} ± {pri.std(ddof=1):.3f}, "
            f"chance {rows[0]['chance']:.2f}; "
            f"better than the prior in {np.mean(diff > 0):.0%} of seeds; mean circular error "
            f"{err.mean():.2f} cells",
            bool(lo > 0),
            float(acc.mean()),
        )
    ]
    if sc.measurements == "microscopic":
        bump = np.array([r["bump_rate"] for r in rows])
        model = np.array([r["model_bump_rate"] for r in rows])
        d = bump - model
        se = d.std(ddof=1) / np.sqrt(d.size)
        out.append(
            Claim(
                sc.name,
                "eqs. (6.1)-(6.2)",
                "the mean-field Poisson model predicts how often a robot bumps into another",
                f"over {sc.seeds} seeds: observed bump rate {bump.mean():.4f}, the model's "
                f"{model.mean():.4f} (difference {d.mean():+.4f} ± {se:.4f} s.e.)",
                bool(abs(d.mean()) <= 3 * se),
                float(d.mean()),
            )
        )
    return out


def run_localization_scenario(sc: LocalizationScenario):
    """The scenario's figure run (seed ``sc.seed``) and its claims over ``sc.seeds`` seeds.

    Parameters
    ----------
    sc : LocalizationScenario
        The scenario to run.

    Returns
    -------
    res : LocalizationResult
        The figure's run, with the scenario recorded in ``res.parameters["scenario"]``.
    claims : list of Claim
        :func:`single_run_claim` of ``res``, then the claims over seeds
        ``0 .. sc.seeds − 1`` (and, with microscopic measurements, the check of
        the bump rate against eqs. 6.1-6.2).
    """
    res = sc.run()
    res.parameters["scenario"] = sc.as_dict()
    return res, [single_run_claim(res, sc.name, sc.seed), *_seed_claims(sc)]


def single_run_claim(res, name: str, seed) -> Claim:
    """The claim one run checks: its PMAP estimate is right more often than the prior alone.

    Parameters
    ----------
    res : LocalizationResult
        The run.
    name : str
        The scenario name the claim carries.
    seed : int
        The run's seed, as shown in the claim's text.

    Returns
    -------
    Claim
        Holds when ``accuracy > prior_accuracy``
        (:func:`distswarm.sim.localization.localization_metrics`); its value is
        the accuracy.
    """
    m = localization_metrics(res)
    return Claim(
        name,
        "§6.3.1, Fig. 6.3",
        "in the figure's run the PMAP estimate is right more often than the prior alone",
        f"seed {seed}: accuracy {m['accuracy']:.3f}, prior alone {m['prior_accuracy']:.3f}, "
        f"smoothed {m['smoothed_accuracy']:.3f}, Viterbi {m['viterbi_accuracy']:.3f}",
        m["accuracy"] > m["prior_accuracy"],
        m["accuracy"],
    )
