"""Hidden Markov model estimators with time-varying emissions (thesis §6.3).

Conventions (as eq. 6.4): ``transition`` is M × M and column-stochastic,
``P[i, j] = Prob(q[k+1] = i | q[k] = j)``; ``emission`` is T × O × M,
``emission[k, o, j] = Prob(γ[k] = o | q[k] = j)`` (eqs. 6.6-6.7, O = 2 for a
bump sensor); ``observations`` are T integers in ``[0, O)``; ``prior`` is the
distribution of ``q[0]``, one transition before the first observation.

The forward pass is scaled: each step's belief is renormalised and the log
normaliser accumulated, so nothing underflows however long the sequence.
"""

from __future__ import annotations

import numpy as np

from ..errors import ParameterError

__all__ = [
    "HMMFilter",
    "check_transition",
    "forward_backward",
    "forward_filter",
    "pmap",
    "viterbi",
]

_STOCH_TOL = 1e-9


def check_transition(transition, *, name: str = "transition") -> np.ndarray:
    """Validate a column-stochastic M × M matrix (M >= 2); returns float64.

    Parameters
    ----------
    transition : array_like (M, M)
        ``P[i, j] = Prob(q[k+1] = i | q[k] = j)`` (eq. 6.4): finite, non-negative,
        each column summing to 1 (within 1e-9).
    name : str, keyword-only
        What the error messages call the matrix (default ``"transition"``).

    Returns
    -------
    ndarray (M, M) float64
        The matrix, as given.

    Raises
    ------
    ParameterError
        If it is not square, has M < 2, a non-finite or negative entry, or a
        column that does not sum to 1.
    """
    P = np.asarray(transition, dtype=np.float64)
    if P.ndim != 2 or P.shape[0] != P.shape[1]:
        raise ParameterError(f"{name} must be a square M x M matrix, got shape {P.shape}")
    if P.shape[0] < 2:
        raise ParameterError(f"{name} needs M >= 2 cells, got M={P.shape[0]}")
    if not np.all(np.isfinite(P)):
        raise ParameterError(f"{name} has non-finite entries")
    if P.min() < 0:
        i, j = np.unravel_index(np.argmin(P), P.shape)
        raise ParameterError(
            f"{name} must be non-negative, got {name}[{i}, {j}]={float(P[i, j])!r}"
        )
    cols = P.sum(axis=0)
    bad = np.flatnonzero(np.abs(cols - 1.0) > _STOCH_TOL)
    if bad.size:
        j = int(bad[0])
        raise ParameterError(
            f"{name} must be column-stochastic (each column sums to 1, "
            f"P[i, j] = Prob(q[k+1] = i | q[k] = j)); column {j} sums to {float(cols[j])!r}"
        )
    return P


def _check_prob_vector(p, M: int, name: str) -> np.ndarray:
    v = np.asarray(p, dtype=np.float64)
    if v.shape != (M,) or not np.all(np.isfinite(v)) or v.min() < 0:
        raise ParameterError(f"{name} must be {M} non-negative finite numbers, got {p!r}")
    if abs(v.sum() - 1.0) > _STOCH_TOL:
        raise ParameterError(f"{name} must sum to 1, got sum {float(v.sum())!r}")
    return v


def _check_inputs(transition, emission, observations, prior):
    P = check_transition(transition)
    M = P.shape[0]
    E = np.asarray(emission, dtype=np.float64)
    if E.ndim != 3 or E.shape[2] != M:
        raise ParameterError(f"emission must be T x O x M with M={M}, got shape {E.shape}")
    obs = np.asarray(observations)
    if obs.ndim != 1 or obs.shape[0] != E.shape[0]:
        raise ParameterError(
            f"observations must be {E.shape[0]} values (one per emission row), "
            f"got shape {obs.shape}"
        )
    O = E.shape[1]
    if obs.size and (
        not np.issubdtype(obs.dtype, np.integer) and not np.all(np.equal(np.mod(obs, 1), 0))
    ):
        raise ParameterError(f"observations must be integers in [0, {O}), got {obs[:5]!r}...")
    obs = obs.astype(np.int64)
    if obs.size and (obs.min() < 0 or obs.max() >= O):
        k = int(np.flatnonzero((obs < 0) | (obs >= O))[0])
        raise ParameterError(f"observations must be in [0, {O}), got observations[{k}]={obs[k]}")
    if not np.all(np.isfinite(E)) or E.min() < 0 or E.max() > 1:
        raise ParameterError("emission probabilities must lie in [0, 1]")
    return P, E, obs, _check_prob_vector(prior, M, "prior")


def _forward(P, E, obs, prior):
    T, M = obs.size, P.shape[0]
    beliefs = np.empty((T, M))
    log_norm = np.empty(T)
    b = prior
    for k in range(T):
        a = E[k, obs[k]] * (P @ b)
        c = a.sum()
        if not c > 0:
            raise ParameterError(
                f"observation {k} (value {obs[k]}) has probability 0 under the model: "
                "the belief cannot be updated"
            )
        b = a / c
        beliefs[k] = b
        log_norm[k] = np.log(c)
    return beliefs, log_norm


def forward_filter(transition, emission, observations, prior, *, return_loglik: bool = False):
    """Filtered beliefs ``δ_k = Prob(q[k] | γ[1..k])`` (thesis eq. 6.8), scaled forward algorithm.

    Parameters
    ----------
    transition : array_like (M, M)
        Column-stochastic (eq. 6.4), ``P[i, j] = Prob(q[k+1] = i | q[k] = j)``, M >= 2.
    emission : array_like (T, O, M)
        Time-varying observation probabilities (eqs. 6.6-6.7).
    observations : array_like (T,)
        Integers in ``[0, O)``, one per emission row.
    prior : array_like (M,)
        Distribution of q[0]; the prediction ``P δ`` comes before each update.
    return_loglik : bool
        Also return ``log Prob(γ[1..T])``.

    Returns
    -------
    beliefs : ndarray (T, M)
        Row k is δ after the k-th observation; every row sums to 1.
    loglik : float
        The log-likelihood ``log Prob(γ[1..T])``, returned (after ``beliefs``, as a
        tuple) only if ``return_loglik``.
    """
    P, E, obs, p0 = _check_inputs(transition, emission, observations, prior)
    beliefs, log_norm = _forward(P, E, obs, p0)
    return (beliefs, float(log_norm.sum())) if return_loglik else beliefs


def forward_backward(transition, emission, observations, prior) -> np.ndarray:
    """Smoothed posteriors ``Prob(q[k] | γ[1..T])``, shape (T, M), for offline use.

    Scaled backward pass: ``β_k = Pᵀ(e_{k+1} ∘ β_{k+1}) / c_{k+1}`` with the
    forward normalisers ``c``, so that ``δ_k ∘ β_k`` is the posterior.

    Parameters
    ----------
    transition : array_like (M, M)
        Column-stochastic, ``P[i, j] = Prob(q[k+1] = i | q[k] = j)`` (eq. 6.4), M >= 2.
    emission : array_like (T, O, M)
        Time-varying observation probabilities in [0, 1],
        ``emission[k, o, j] = Prob(γ[k] = o | q[k] = j)`` (eqs. 6.6-6.7).
    observations : array_like (T,)
        Integers in ``[0, O)``, one per emission row.
    prior : array_like (M,)
        Distribution of ``q[0]``, one transition before the first observation.

    Returns
    -------
    ndarray (T, M)
        Row k is the posterior of the cell at the k-th observation; every row
        sums to 1.

    Raises
    ------
    ParameterError
        If an input has the wrong shape or values, or an observation has
        probability 0 under the model.
    """
    P, E, obs, p0 = _check_inputs(transition, emission, observations, prior)
    beliefs, log_norm = _forward(P, E, obs, p0)
    T, M = beliefs.shape
    post = np.empty_like(beliefs)
    beta = np.ones(M)
    for k in range(T - 1, -1, -1):
        g = beliefs[k] * beta
        post[k] = g / g.sum()
        if k:
            beta = P.T @ (E[k, obs[k]] * beta) / np.exp(log_norm[k])
    return post


def viterbi(transition, emission, observations, prior) -> np.ndarray:
    """Most probable cell path ``argmax Prob(q[1..T] | γ[1..T])``, shape (T,), in log space.

    Ties go to the lowest cell index.

    Parameters
    ----------
    transition : array_like (M, M)
        Column-stochastic, ``P[i, j] = Prob(q[k+1] = i | q[k] = j)`` (eq. 6.4), M >= 2.
    emission : array_like (T, O, M)
        Time-varying observation probabilities in [0, 1],
        ``emission[k, o, j] = Prob(γ[k] = o | q[k] = j)`` (eqs. 6.6-6.7).
    observations : array_like (T,)
        Integers in ``[0, O)``, one per emission row.
    prior : array_like (M,)
        Distribution of ``q[0]``, one transition before the first observation.

    Returns
    -------
    ndarray (T,) int64
        The cell at each observation (empty when T = 0).

    Raises
    ------
    ParameterError
        If an input has the wrong shape or values.
    """
    P, E, obs, p0 = _check_inputs(transition, emission, observations, prior)
    T, M = obs.size, P.shape[0]
    with np.errstate(divide="ignore"):
        logP = np.log(P)
        logE = np.log(E)
        score = np.log(P @ p0) + logE[0, obs[0]] if T else np.empty(0)
    back = np.zeros((T, M), dtype=np.int64)
    for k in range(1, T):
        cand = logP + score[None, :]  # cand[i, j]: come to i from j
        back[k] = np.argmax(cand, axis=1)
        score = cand[np.arange(M), back[k]] + logE[k, obs[k]]
    path = np.empty(T, dtype=np.int64)
    if T:
        path[-1] = int(np.argmax(score))
        for k in range(T - 1, 0, -1):
            path[k - 1] = back[k, path[k]]
    return path


def pmap(beliefs) -> np.ndarray:
    """PMAP estimate (thesis eq. 6.9): each belief row's most probable cell (ties: the lowest).

    Parameters
    ----------
    beliefs : array_like (..., M)
        Distributions over the M cells along the last axis, e.g. (T, M) filtered
        beliefs or smoothed posteriors.

    Returns
    -------
    ndarray (...,) int
        The arg-max cell of each row.
    """
    return np.argmax(np.asarray(beliefs), axis=-1)


class HMMFilter:
    """Streaming forward filter: feed one observation at a time.

    Parameters
    ----------
    transition : array_like (M, M)
        Column-stochastic, ``P[i, j] = Prob(q[k+1] = i | q[k] = j)`` (eq. 6.4), M >= 2.
    prior : array_like (M,)
        Distribution of q[0].

    Examples
    --------
    >>> import numpy as np
    >>> f = HMMFilter(np.array([[0.9, 0.2], [0.1, 0.8]]), [0.5, 0.5])
    >>> belief, estimate = f.step(1, np.array([[0.7, 0.4], [0.3, 0.6]]))
    >>> int(estimate), round(float(belief.sum()), 12)
    (1, 1.0)
    """

    def __init__(self, transition, prior):
        self.P = check_transition(transition)
        self.belief = _check_prob_vector(prior, self.P.shape[0], "prior").copy()
        self.k = 0
        self.loglik = 0.0

    @property
    def M(self) -> int:
        """Number of cells."""
        return self.P.shape[0]

    def predict(self) -> np.ndarray:
        """The belief one transition ahead, without changing the state.

        Returns
        -------
        ndarray, shape (M,)
            ``P δ``, the current belief pushed through the transition matrix.
        """
        return self.P @ self.belief

    def step(self, observation, emission) -> tuple[np.ndarray, int]:
        """Predict, then update with ``observation`` and its ``emission`` (O × M) of this step.

        Returns the new belief (a copy) and its PMAP cell.

        Parameters
        ----------
        observation : int
            This step's reading, an integer in ``[0, O)`` (a bump sensor: 0 or 1).
        emission : array_like (O, M)
            This step's observation probabilities,
            ``emission[o, j] = Prob(γ = o | q = j)``.

        Returns
        -------
        belief : ndarray, shape (M,)
            The updated belief (a copy); it sums to 1.
        estimate : int
            Its PMAP cell (eq. 6.9), the most probable (ties: the lowest).
        """
        E, o = _check_step(emission, observation, self.M)
        b, log_norm = _forward(self.P, E, o, self.belief)
        self.belief = b[0]
        self.loglik += float(log_norm[0])
        self.k += 1
        return self.belief.copy(), int(np.argmax(self.belief))


def _check_step(emission, observation, M):
    E = np.asarray(emission, dtype=np.float64)
    if E.ndim != 2 or E.shape[1] != M:
        raise ParameterError(f"emission of one step must be O x M with M={M}, got shape {E.shape}")
    o = np.asarray(observation)
    if o.shape != () or o != np.round(o) or not 0 <= int(o) < E.shape[0]:
        raise ParameterError(
            f"observation must be an integer in [0, {E.shape[0]}), got {observation!r}"
        )
    return E[None], np.array([int(o)])
