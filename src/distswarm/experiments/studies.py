"""Built-in studies: sweep specs shipped with the package."""

from __future__ import annotations

from importlib import resources

from ..errors import ParameterError
from .spec import SweepSpec, load_spec

__all__ = ["LOCALIZATION_BASE", "STUDIES", "study_path", "study_spec"]

#: study name -> (spec file in distswarm/studies, x axis, line parameter)
STUDIES = {
    "aggregation": ("aggregation.toml", "s_over_r", "n"),
    "critical-speed": ("critical_speed.toml", "s_over_r", "n"),
    "leader-step": ("leader_step.toml", "speed", None),
    "localization": ("localization.toml", None, "measurements"),
    "countermeasures": ("countermeasures.toml", "v_p_max", "policy"),
    "defence-cost": ("defence_cost.toml", "intruders", "policy"),
    "comparison": ("comparison.toml", "n", "method"),
    "vicsek": ("vicsek.toml", "eta", "n"),
}


#: The centre of the localization study (the Fig. 6.3 scenario): each factor is varied
#: alone around it; filter_agents / filter_epsilon = 0 mean "the truth".
LOCALIZATION_BASE = {
    "agents": 45,
    "robot_radius": 0.01,
    "epsilon": 0.07,
    "filter_agents": 0,
    "filter_epsilon": 0.0,
    "start": "known",
}


def study_path(name: str):
    """Path of a built-in study's TOML spec.

    Parameters
    ----------
    name : str
        A key of :data:`STUDIES` (``"aggregation"``, ``"critical-speed"``, ...).

    Returns
    -------
    importlib.resources.abc.Traversable
        The spec file inside the package's ``studies`` folder.

    Raises
    ------
    ParameterError
        If ``name`` is not a built-in study.
    """
    if name not in STUDIES:
        raise ParameterError(f"unknown study {name!r}; known: {', '.join(STUDIES)}")
    return resources.files("distswarm").joinpath("studies", STUDIES[name][0])


def study_spec(name: str) -> SweepSpec:
    """The :class:`SweepSpec` of a built-in study.

    Parameters
    ----------
    name : str
        A key of :data:`STUDIES`.

    Returns
    -------
    SweepSpec
        The study's spec, read with :func:`load_spec`.

    Raises
    ------
    ParameterError
        If ``name`` is not a built-in study (or its spec file is invalid).
    """
    with resources.as_file(study_path(name)) as p:
        return load_spec(p)
