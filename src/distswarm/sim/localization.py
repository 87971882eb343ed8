"""Localization runs (thesis Ch. 6, §6.3): generate measurements, filter them, score, save."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._validate import check_int, check_positive, check_rng
from ..errors import ParameterError
from ..localization.hmm import forward_backward, forward_filter, pmap, viterbi
from ..localization.localizer import circular_error
from ..localization.model import THESIS_WIDTHS, CircularTrack, CollisionModel, simulate_microscopic
from ..params import LocalizationParams
from ..records import RecordedRun

__all__ = ["LocalizationResult", "load_localization", "localization_metrics", "run_localization"]

MEASUREMENTS = LocalizationParams.info()["measurements"].choices
STARTS = LocalizationParams.info()["start"].choices


@dataclass
class LocalizationResult(RecordedRun):
    """One localization run (T steps, M cells).

    The fields of every :class:`~distswarm.records.RecordedRun` besides; a
    localization run has no events and ends at its last step (status
    ``final_time``).

    Parameters
    ----------
    cells : ndarray of int, shape (T + 1,)
        The observed robot's true cell ``q[0..T]``.
    observations : ndarray, shape (T,)
        The bumps ``γ[1..T]`` (1: a collision at that step, 0: none).
    beliefs : ndarray, shape (T, M)
        The filtered beliefs ``δ_k`` (eq. 6.8), one distribution over the cells per step.
    smoothed : ndarray, shape (T, M)
        The forward-backward posteriors.
    viterbi : ndarray of int, shape (T,)
        The most probable path of cells.
    prior_only : ndarray, shape (T, M)
        ``P^k δ_0``: the belief with no measurement.
    occupancy : ndarray, shape (T + 1, M)
        The filter's ``μ[k]`` (eq. 6.5).
    collision_probability : ndarray, shape (T + 1, M)
        The filter's ``φ[k]`` (eq. 6.2).
    robots : dict of str to ndarray, optional
        Every robot of a run with several filters (the Robotarium's), or None:
        ``cells`` (T + 1, N) true cells, ``assigned`` (T + 1, N) the chain's cells,
        ``positions`` (T + 1, N, 2) the centres at each step's end, ``observations``
        (T, N) bumps, ``beliefs`` (T, N, M) filtered, ``prior_only`` (T, N, M); robot 0
        is the run's own.
    events : list of Event
        The run's events in time order (:class:`~distswarm.records.Event`).
    status : Status
        Why the run ended.
    message : str
        How the run ended, in words (e.g. ``"reached t_final"``).
    parameters : dict
        What the run function used, JSON-ready: enough to replay the run.
    seed : int or None
        The seed recorded for provenance, None where the run was given none.
    version : str
        The distswarm version that made the run.
    system : str
        The system simulated (as :class:`~distswarm.records.RecordedRun` lists them).
    params : Params or None
        The system's parameter dataclass, where the run was made from one.
    """

    FORMAT = "distswarm-localization"

    cells: np.ndarray  #: (T + 1,) the observed robot's true cell q[0..T]
    observations: np.ndarray  #: (T,) bumps γ[1..T]
    beliefs: np.ndarray  #: (T, M) filtered δ_k (eq. 6.8)
    smoothed: np.ndarray  #: (T, M) forward-backward posteriors
    viterbi: np.ndarray  #: (T,) most probable path
    prior_only: np.ndarray  #: (T, M) P^k δ_0: the belief with no measurement
    occupancy: np.ndarray  #: (T + 1, M) the filter's μ[k] (eq. 6.5)
    collision_probability: np.ndarray  #: (T + 1, M) the filter's φ[k] (eq. 6.2)
    #: every robot of a run with several filters (the Robotarium's), or None: ``cells``
    #: (T + 1, N) true cells, ``assigned`` (T + 1, N) the chain's cells, ``positions``
    #: (T + 1, N, 2) the centres at each step's end, ``observations`` (T, N) bumps,
    #: ``beliefs`` (T, N, M) filtered, ``prior_only`` (T, N, M); robot 0 is the run's own
    robots: dict | None = None

    @property
    def estimate(self) -> np.ndarray:
        """PMAP cells (eq. 6.9), shape (T,)."""
        return pmap(self.beliefs)

    @property
    def M(self) -> int:
        """Number of cells of the track."""
        return self.beliefs.shape[1]

    @property
    def times(self) -> np.ndarray:
        """The steps k = 1..T of the measurements, as floats."""
        return np.arange(1, self.observations.size + 1, dtype=np.float64)

    def _layout(self):
        data = {
            "cell": ("step", self.cells[1:]),
            "observation": ("step", self.observations),
            "belief": (("step", "cell_index"), self.beliefs),
            "estimate": ("step", self.estimate),
            "smoothed": (("step", "cell_index"), self.smoothed),
            "viterbi": ("step", self.viterbi),
            "prior_only": (("step", "cell_index"), self.prior_only),
            "occupancy": (("step0", "cell_index"), self.occupancy),
            "collision_probability": (("step0", "cell_index"), self.collision_probability),
        }
        if self.robots is not None:
            dims = {
                "cells": ("step0", "robot"),
                "assigned": ("step0", "robot"),
                "positions": ("step0", "robot", "xy"),
                "observations": ("step", "robot"),
                "beliefs": ("step", "robot", "cell_index"),
                "prior_only": ("step", "robot", "cell_index"),
            }
            data.update({f"robot_{k}": (d, np.asarray(self.robots[k])) for k, d in dims.items()})
        coords = {
            "step": np.arange(1, self.observations.size + 1),
            "step0": np.arange(self.observations.size + 1),
            "cell_index": np.arange(self.M),
        }
        return data, coords, {"initial_cell": int(self.cells[0])}

    @classmethod
    def _system_v1(cls, parameters):
        return "localization"

    @classmethod
    def _from_layout(cls, ds, version, common):
        if version == 1:  # format 1 recorded neither status nor message
            common = {**common, "message": f"ran {ds.sizes['step']} steps"}
        return cls(
            cells=np.concatenate([[int(ds.attrs["initial_cell"])], ds["cell"].values]),
            observations=ds["observation"].values,
            beliefs=ds["belief"].values,
            smoothed=ds["smoothed"].values,
            viterbi=ds["viterbi"].values,
            prior_only=ds["prior_only"].values,
            occupancy=ds["occupancy"].values,
            collision_probability=ds["collision_probability"].values,
            robots={
                k[len("robot_") :]: ds[k].values for k in ds.data_vars if k.startswith("robot_")
            }
            or None,
            **common,
        )


def load_localization(path) -> LocalizationResult:
    """Read a run written by :meth:`LocalizationResult.save` (:func:`distswarm.load` reads any).

    Parameters
    ----------
    path : str or path-like
        The netCDF-4 file.

    Returns
    -------
    LocalizationResult
        The run, from this or an earlier format version.

    Raises
    ------
    ParameterError
        If the file holds another kind of run, a format this version does not
        read, or is damaged.
    """
    return LocalizationResult.read(path)


def run_localization(
    params: LocalizationParams | None = None,
    *,
    seed: int = 0,
    widths=THESIS_WIDTHS,
    collision_area: float | None = None,
) -> LocalizationResult:
    """Generate bumps on the circular track (§6.3.1) and localize from them.

    Parameters
    ----------
    params : LocalizationParams, optional
        N, ε, T, the footprint, the band thickness, how bumps are made, the
        filter's prior and what it believes (default ``LocalizationParams()``,
        the thesis' set-up; 0.01 and 0.1 for the footprint and thickness are
        ours, the thesis gives neither). ``filter_agents`` / ``filter_epsilon``
        of 0 mean the truth.
    seed : int
        ``numpy.random.default_rng(seed)`` draws everything.
    widths : sequence of float
        The track's cell widths (default the thesis', §6.3.1).
    collision_area : float, optional
        A of eq. (6.2); default ``π(2r)²`` with r = ``params.robot_radius``.

    Returns
    -------
    LocalizationResult
        The true cells, the bumps and what the filter made of them (filtered,
        smoothed, Viterbi, prior alone); ``parameters`` holds ``params.to_dict()``
        with the widths, the collision area and the filter's N and ε as used.

    Examples
    --------
    >>> import distswarm as ds
    >>> res = ds.run_localization(ds.LocalizationParams(steps=50), seed=1)
    >>> print(res.status, res.system, res.cells.shape, res.beliefs.shape)
    final_time localization (51,) (50, 10)
    """
    if params is None:
        params = LocalizationParams()
    elif not isinstance(params, LocalizationParams):
        raise ParameterError(
            f"params must be a distswarm.params.LocalizationParams, got {type(params).__name__}"
        )
    epsilon, agents, steps = params.epsilon, params.agents, params.steps
    robot_radius, thickness = params.robot_radius, params.thickness
    measurements, start = params.measurements, params.start
    filter_agents = params.filter_agents or None
    filter_epsilon = params.filter_epsilon or None
    seed = check_int("seed", seed, minimum=0)
    rng = check_rng(np.random.default_rng(seed))
    track = CircularTrack(tuple(np.asarray(widths, dtype=float)), thickness)
    P = track.transition(epsilon)
    r = check_positive("robot_radius", robot_radius)
    area = np.pi * (2 * r) ** 2 if collision_area is None else collision_area
    truth = CollisionModel(P, track.areas, agents=agents, collision_area=area)
    steps = check_int("steps", steps, minimum=1)
    if measurements == "model":
        q, gamma = truth.sample(steps, rng=rng)
    else:
        run = simulate_microscopic(track, P, agents=agents, robot_radius=r, steps=steps, rng=rng)
        q, gamma = run.cells[:, 0], run.observations
    belief_model = truth.with_parameters(
        agents=filter_agents,
        transition=None if filter_epsilon is None else track.transition(filter_epsilon),
    )
    M = track.M
    prior = np.eye(M)[q[0]] if start == "known" else np.full(M, 1.0 / M)
    G = belief_model.emission(steps)
    beliefs = forward_filter(belief_model.P, G, gamma, prior)
    prior_only = np.empty((steps, M))
    b = prior
    for k in range(steps):
        b = belief_model.P @ b
        prior_only[k] = b
    return LocalizationResult(
        cells=q,
        observations=gamma,
        beliefs=beliefs,
        smoothed=forward_backward(belief_model.P, G, gamma, prior),
        viterbi=viterbi(belief_model.P, G, gamma, prior),
        prior_only=prior_only,
        occupancy=belief_model.occupancy(steps),
        collision_probability=belief_model.collision_probability(steps),
        parameters={
            **params.to_dict(),  # as given: LocalizationParams.from_dict reads them back
            "widths": list(track.widths),
            "collision_area": float(area),
            "filter_agents_used": int(belief_model.agents),
            "filter_epsilon_used": float(epsilon if filter_epsilon is None else filter_epsilon),
        },
        seed=seed,
        message=f"ran {steps} steps",
        system="localization",
        params=params,
    )


def localization_metrics(res: LocalizationResult) -> dict:
    """Scores of a run over k = 1..T.

    ``accuracy`` (fraction of steps whose PMAP cell is the true one),
    ``circular_error`` (mean cell distance around the ring), the same for the
    smoothed posteriors (``smoothed_accuracy``), the Viterbi path
    (``viterbi_accuracy``) and the prior alone with no measurement
    (``prior_accuracy``, ``prior_circular_error``); ``chance`` = 1/M;
    ``bump_rate`` (observed) and ``model_bump_rate`` (mean φ along the true
    path, what the filter expected).

    Parameters
    ----------
    res : LocalizationResult
        The run.

    Returns
    -------
    dict of str to float
        The scores above.
    """
    q = res.cells[1:]
    M = res.M
    est = res.estimate
    pri = pmap(res.prior_only)
    phi = res.collision_probability[np.arange(1, q.size + 1), q]
    return {
        "accuracy": float(np.mean(est == q)),
        "circular_error": float(np.mean(circular_error(est, q, M))),
        "smoothed_accuracy": float(np.mean(pmap(res.smoothed) == q)),
        "viterbi_accuracy": float(np.mean(res.viterbi == q)),
        "prior_accuracy": float(np.mean(pri == q)),
        "prior_circular_error": float(np.mean(circular_error(pri, q, M))),
        "chance": 1.0 / M,
        "bump_rate": float(np.mean(res.observations)),
        "model_bump_rate": float(np.mean(phi)),
    }
