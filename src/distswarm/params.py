"""One parameter model per system: frozen, keyword-only dataclasses, validated where built.

A changed copy is ``dataclasses.replace(p, t_final=50.0)`` (validated again).
Every entry point derives its parameters from these classes: the CLI's flags,
their help text and defaults (:mod:`distswarm.cli`), the keys a TOML file may
hold, the sweep tasks' defaults and types (:mod:`distswarm.experiments.tasks`)
and the provenance written into result files. A default is written here once.

Each field carries its meaning, unit, bounds and choices in its metadata, so
that an error names the parameter, the bound and the value::

    >>> AggregationParams(s_over_r=0.9)
    Traceback (most recent call last):
    ...
    distswarm.errors.ParameterError: s_over_r must be > 1, got s_over_r=0.9

The seed is not a parameter of a system: it is passed beside the parameters
(and recorded beside them), so that a sweep can run one parameter set under
many seeds.

This module sits at the bottom of the package: it imports nothing of
distswarm but :mod:`distswarm.errors`.
"""

from __future__ import annotations

import math
import types
import typing
from dataclasses import MISSING, dataclass, field, fields
from numbers import Integral, Real
from typing import Any, ClassVar

from .errors import ParameterError

__all__ = [
    "ADDED_FIELDS",
    "COMPARISON_METHODS",
    "ENCOUNTER_POLICIES",
    "LEADER_MODES",
    "SYSTEMS",
    "AggregationParams",
    "ComparisonParams",
    "ConsensusParams",
    "CriticalSpeedParams",
    "EncounterParams",
    "FlockingParams",
    "GuidanceParams",
    "HijackParams",
    "LargeSwarmParams",
    "LeaderFollowerParams",
    "LocalizationParams",
    "ParamInfo",
    "Params",
    "TrackGuidanceParams",
    "VicsekParams",
    "param",
]

#: The evader's avoidance policies (thesis §3.3 and the countermeasures of §3.6).
ENCOUNTER_POLICIES = ("deterministic", "random-side", "random-margin", "random", "orca")
#: Which end of the evader's current gap eq. (3.12) steers to when its desired heading is
#: blocked: ``"current"``, the end closest to the current heading φe along the gap (eq. 3.12
#: as the reading notes read it, the default); ``"desired"``, the end closest to φ0 (a named
#: variant). Either way the turn stays in the gap (Definition 2).
BOUNDARY_RULES = ("current", "desired")
BOUNDARY_DEFAULT = "current"  #: the evader's default rule, :data:`BOUNDARY_RULES`
#: The leader's control laws: eq. (5.2), eq. (5.6), eqs. (5.10)-(5.12).
LEADER_MODES = ("mixed", "stubborn", "feedback")


def param(
    default,
    help: str,
    *,
    unit: str | None = None,
    choices: tuple | None = None,
    minimum: float | None = None,
    maximum: float | None = None,
    exclusive: bool = False,
    flag: str | None = None,
):
    """A field of a :class:`Params` class with its help text, unit, choices and bounds.

    ``minimum``/``maximum`` bound the value (strictly when ``exclusive``);
    ``flag`` overrides the CLI flag derived from the name (``t_final`` →
    ``--t-final``).

    Parameters
    ----------
    default : object
        The field's default value.
    help : str
        What the parameter means (the CLI help line, the error messages).
    unit : str, optional, keyword-only
        Its unit, e.g. ``"length"`` or ``"time"`` (default none).
    choices : tuple, optional, keyword-only
        The only values allowed (default any).
    minimum, maximum : float, optional, keyword-only
        Lower and upper bounds (default unbounded).
    exclusive : bool, keyword-only
        Whether the bounds are strict (default False).
    flag : str, optional, keyword-only
        The CLI flag (default derived from the field's name).

    Returns
    -------
    dataclasses.Field
        ``field(default=default)`` with the rest in its ``metadata``.
    """
    meta = dict(
        help=help,
        unit=unit,
        choices=choices,
        minimum=minimum,
        maximum=maximum,
        exclusive=exclusive,
        flag=flag,
    )
    return field(default=default, metadata=meta)


@dataclass(frozen=True)
class ParamInfo:
    """What one parameter is: the source the CLI help, TOML checks and tasks read.

    Built by :meth:`Params.info` from a field's annotation and :func:`param` metadata.

    Parameters
    ----------
    name : str
        The field's name, e.g. ``"t_final"``.
    type : type
        The value's base type: ``int``, ``float``, ``str`` or ``bool``.
    optional : bool
        Whether None is a valid value (meaning "derived", see the help).
    default : object
        The default value (None for an optional parameter without one).
    help : str
        What the parameter means (the CLI help line, the error messages).
    unit : str or None
        Its unit, e.g. ``"length"`` or ``"time"``; None where it has none.
    choices : tuple or None
        The only values allowed; None for any.
    minimum : float or None
        Lower bound; None for unbounded.
    maximum : float or None
        Upper bound; None for unbounded.
    exclusive : bool
        Whether the bounds are strict.
    flag : str
        The CLI flag, e.g. ``"--t-final"``.
    """

    name: str
    type: type  #: int, float, str or bool
    optional: bool  #: None is a valid value (meaning "derived", see the help)
    default: Any
    help: str
    unit: str | None
    choices: tuple | None
    minimum: float | None
    maximum: float | None
    exclusive: bool
    flag: str

    def describe(self) -> str:
        """The help line: meaning, unit, choices and default.

        Returns
        -------
        str
            ``"<help> [<unit>] (default: <default>)"``, e.g.
            ``"desired inter-agent distance r [length] (default: 1)"``.
        """
        parts = [self.help]
        if self.unit:
            parts.append(f"[{self.unit}]")
        text = " ".join(parts)
        default = "none" if self.default is None else _show(self.default)
        return f"{text} (default: {default})"

    def check(self, value):
        """``value`` checked against type, bounds and choices; an int is taken as a float.

        Parameters
        ----------
        value : object
            The value to check: a Python or NumPy scalar, or None.

        Returns
        -------
        object
            The value as the parameter's type: a NumPy scalar as its Python value,
            an int as a float for a float parameter (a non-finite float is
            refused); None where the parameter is optional and ``value`` is None.

        Raises
        ------
        ParameterError
            If ``value`` has the wrong type, is not one of the choices or lies
            outside the bounds, naming the parameter, the bound and the value.
        """
        name = self.name
        if value is None:
            if self.optional:
                return None
            raise ParameterError(f"{name} must be given, got {name}=None")
        want = self.type
        if hasattr(value, "dtype") and getattr(value, "shape", None) == ():  # a NumPy scalar
            value = value.item()
        is_bool = isinstance(value, bool)
        if want is bool:
            if not is_bool:
                raise ParameterError(f"{name} must be true or false, got {name}={value!r}")
            return value
        if want is int:
            if is_bool or not isinstance(value, Integral):
                raise ParameterError(f"{name} must be an integer, got {name}={value!r}")
            value = int(value)
        elif want is float:
            if is_bool or not isinstance(value, Real):
                raise ParameterError(f"{name} must be a real number, got {name}={value!r}")
            try:
                value = float(value)
            except OverflowError:
                value = math.inf
            if not math.isfinite(value):
                raise ParameterError(f"{name} must be finite, got {name}={value!r}")
        elif want is str:
            if not isinstance(value, str):
                raise ParameterError(f"{name} must be a string, got {name}={value!r}")
        if self.choices is not None and value not in self.choices:
            raise ParameterError(
                f"{name} must be one of {', '.join(map(str, self.choices))}, got {name}={value!r}"
            )
        lo, hi, strict = self.minimum, self.maximum, self.exclusive
        if lo is not None and (value <= lo if strict else value < lo):
            raise ParameterError(
                f"{name} must be {'>' if strict else '>='} {_show(lo)}, got {name}={value!r}"
            )
        if hi is not None and (value >= hi if strict else value > hi):
            raise ParameterError(
                f"{name} must be {'<' if strict else '<='} {_show(hi)}, got {name}={value!r}"
            )
        return value


def _show(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return f"{v:g}"
    return str(v)


def _base_type(hint) -> tuple[type, bool]:
    """(type, optional) of an annotation such as ``float`` or ``float | None``."""
    args = typing.get_args(hint)
    if isinstance(hint, types.UnionType) or typing.get_origin(hint) is typing.Union:
        rest = [a for a in args if a is not type(None)]
        if len(rest) != 1:
            raise TypeError(f"unsupported parameter annotation {hint!r}")
        return rest[0], True
    return hint, False


class Params:
    """Base of the parameter classes: validation, (de)serialisation and the field table.

    Subclasses are ``@dataclass(frozen=True, kw_only=True)`` with every field
    made by :func:`param`. ``system`` names the system (the CLI's
    ``distswarm run <system>`` and a TOML file's table).
    """

    system: ClassVar[str] = ""

    def __post_init__(self):
        for info in self.info().values():
            object.__setattr__(self, info.name, info.check(getattr(self, info.name)))
        self._check()

    def _check(self) -> None:
        """Checks that involve more than one field (subclasses override)."""

    @classmethod
    def info(cls) -> dict[str, ParamInfo]:
        """Every parameter's :class:`ParamInfo`, in declaration order."""
        cached = cls.__dict__.get("_info_cache")
        if cached is not None:
            return cached
        hints = typing.get_type_hints(cls)
        out = {}
        for f in fields(cls):
            m = f.metadata
            want, optional = _base_type(hints[f.name])
            default = f.default if f.default is not MISSING else None
            out[f.name] = ParamInfo(
                name=f.name,
                type=want,
                optional=optional,
                default=default,
                help=m.get("help", ""),
                unit=m.get("unit"),
                choices=m.get("choices"),
                minimum=m.get("minimum"),
                maximum=m.get("maximum"),
                exclusive=m.get("exclusive", False),
                flag=m.get("flag") or "--" + f.name.replace("_", "-"),
            )
        cls._info_cache = out
        return out

    @classmethod
    def defaults(cls) -> dict:
        """``{name: default}`` for every parameter."""
        return {k: v.default for k, v in cls.info().items()}

    @classmethod
    def from_dict(cls, mapping: dict, *, source: str | None = None):
        """Build from a mapping (a TOML table, a file's attributes); refuse unknown keys.

        Parameters
        ----------
        mapping : dict
            Parameter name to value; the names not given take their defaults.
        source : str, optional, keyword-only
            Where the mapping came from (e.g. a file's name), put in front of an
            error message (default none).

        Returns
        -------
        Params
            An instance of this class, validated.

        Raises
        ------
        ParameterError
            Naming the unknown key(s) and the valid ones, or the parameter
            whose value is wrong, with ``source`` (where the mapping came
            from, e.g. a file's name) in front.
        """
        where = f"{source}: " if source else ""
        if not isinstance(mapping, dict):
            raise ParameterError(f"{where}expected a table of parameters, got {mapping!r}")
        known = cls.info()
        unknown = sorted(set(mapping) - set(known))
        if unknown:
            raise ParameterError(
                f"{where}unknown {cls.system} parameter(s) {', '.join(unknown)}; "
                f"valid: {', '.join(known)}"
            )
        try:
            return cls(**mapping)
        except ParameterError as err:
            if not source:
                raise
            raise ParameterError(f"{where}{err}") from None

    def to_dict(self) -> dict:
        """``{name: value}``, plain Python values (JSON/TOML/netCDF attributes).

        Returns
        -------
        dict
            Every parameter's name to its value, in declaration order;
            :meth:`from_dict` rebuilds an equal instance from it.
        """
        return {k: getattr(self, k) for k in self.info()}


def _system(name: str):
    def wrap(cls):
        cls = dataclass(frozen=True, kw_only=True)(cls)
        cls.system = name
        return cls

    return wrap


def _r():
    return param(1.0, "desired inter-agent distance r", unit="length", minimum=0, exclusive=True)


def _boundary():
    return param(
        BOUNDARY_DEFAULT,
        "which gap end eq. (3.12) steers to: closest to the current or the desired heading",
        choices=BOUNDARY_RULES,
    )


def _feedforward():
    return param(False, "the evader adds the boundary's rate to its heading law (not in eq. 3.13)")


def _s_over_r(default: float):
    return param(
        default, "sensing radius over r: s = s_over_r * r (s > r)", minimum=1, exclusive=True
    )


def _step_dt():
    return param(
        0.05,
        "discrete step; in continuous time the recording interval",
        unit="time",
        minimum=0,
        exclusive=True,
    )


def _speed_tol():
    return param(
        1e-6, "stop when the largest speed max_i |u_i| falls below tol", minimum=0, exclusive=True
    )


def _robot_radius():
    return param(
        0.01,
        "footprint radius r (collision area pi (2r)^2)",
        unit="length",
        minimum=0,
        exclusive=True,
    )


def _projection():
    return param(
        0.05,
        "distance ahead of a robot of the point its input steers (the si-to-uni mapping)",
        unit="m",
        minimum=0,
        exclusive=True,
    )


def _thickness():
    return param(0.1, "the track's band thickness", unit="length", minimum=0, exclusive=True)


# -- Ch. 4: aggregation -----------------------------------------------------------------


@_system("aggregation")
class AggregationParams(Params):
    """The aggregation protocol of thesis Ch. 4 (eqs. 4.4-4.6) from a random connected start.

    Parameters
    ----------
    n : int, default 12
        Number of agents, >= 2.
    r : float, default 1.0
        Desired inter-agent distance r (length), > 0.
    s_over_r : float, default 1.2
        Sensing radius over ``r``, > 1: the sensing radius is ``s = s_over_r · r``.
    method : {"continuous", "discrete"}, default "continuous"
        Continuous time, eq. (4.4), with located switches, or the discrete step
        of eq. (4.6).
    dt : float, default 0.05
        The discrete step (time), > 0; in continuous time the recording interval.
    t_final : float, default 300.0
        Final time, > 0.
    tol : float, default 1e-6
        Stop when the largest speed ``max_i ‖u_i‖`` falls below it, > 0.

    Examples
    --------
    >>> import dataclasses, distswarm as ds
    >>> p = ds.AggregationParams(n=8, s_over_r=1.5)
    >>> p.s
    1.5
    >>> dataclasses.replace(p, t_final=50.0).t_final
    50.0
    """

    n: int = param(12, "number of agents", minimum=2)
    r: float = _r()
    s_over_r: float = _s_over_r(1.2)
    method: str = param(
        "continuous",
        "continuous time, eq. (4.4), with located switches, or the discrete step of eq. (4.6)",
        choices=("continuous", "discrete"),
    )
    dt: float = _step_dt()
    t_final: float = param(300.0, "final time", unit="time", minimum=0, exclusive=True)
    tol: float = _speed_tol()

    @property
    def s(self) -> float:
        """The sensing radius s = s_over_r · r."""
        return self.s_over_r * self.r


# -- Ch. 5: leader-follower -------------------------------------------------------------


@_system("leader-follower")
class LeaderFollowerParams(Params):
    """A leader driving the swarm (thesis §5.3: eqs. 5.2, 5.6, 5.10-5.12).

    Parameters
    ----------
    n : int, default 12
        Number of agents, the leader included, >= 2.
    r : float, default 1.0
        Desired inter-agent distance r (length), > 0.
    s_over_r : float, default 1.5
        Sensing radius over ``r``, > 1: the sensing radius is ``s = s_over_r · r``.
    mode : {"mixed", "stubborn", "feedback"}, default "stubborn"
        The leader's law: mixed input (eq. 5.2), stubborn (eq. 5.6) or distance
        feedback (eqs. 5.10-5.12).
    leader : str, default "random"
        The leader: an agent index (as a string, e.g. ``"0"``), or a rule of
        :func:`~distswarm.behaviors.choose_leader`: ``"last"``, ``"random"``,
        ``"degree"``, ``"closeness"``, ``"eigenvector"``.
    start : {"aggregated", "random_connected"}, default "aggregated"
        A random connected start, run to rest first (``"aggregated"``) or not.
    reference : {"step", "ramp", "waypoints"}, default "step"
        The reference signal ``u_ref``.
    speed : float, default 0.05
        Step speed, ramp end speed or path speed of ``u_ref`` (length/time), > 0.
    heading : float, default 0.0
        Heading of the step and the ramp, in radians.
    t0 : float, default 0.0
        Time the reference starts, >= 0.
    ramp_end : float, optional
        Time the ramp reaches ``speed``, > ``t0``; needed by ``reference="ramp"``
        (default None).
    waypoints : str, optional
        The path of ``reference="waypoints"`` (length), as ``"x,y;x,y;..."``
        (default None).
    isolated : {"stop", "reference"}, default "stop"
        Whether a feedback leader with no neighbours stops or follows ``u_ref``.
    dt : float, default 0.05
        Recording interval, > 0.
    t_final : float, default 100.0
        Final time, > 0.
    tol : float, default 1e-6
        Stop when ``max_i ‖u_i − u_leader‖`` falls below it, > 0.

    Examples
    --------
    >>> import distswarm as ds
    >>> p = ds.LeaderFollowerParams(mode="feedback", speed=0.1)
    >>> p.system, p.mode, p.s
    ('leader-follower', 'feedback', 1.5)
    """

    n: int = param(12, "number of agents, the leader included", minimum=2)
    r: float = _r()
    s_over_r: float = _s_over_r(1.5)
    mode: str = param(
        "stubborn",
        "mixed-input leader (eq. 5.2), stubborn (eq. 5.6) or distance feedback (eqs. 5.10-5.12)",
        choices=LEADER_MODES,
    )
    leader: str = param(
        "random",
        "the leader: an agent index, or a rule: last, random, degree, closeness, eigenvector",
    )
    start: str = param(
        "aggregated",
        "random connected start, run to rest first (aggregated) or not",
        choices=("aggregated", "random_connected"),
    )
    reference: str = param(
        "step", "the reference signal u_ref", choices=("step", "ramp", "waypoints")
    )
    speed: float = param(
        0.05,
        "step speed, ramp end speed or path speed of u_ref",
        unit="length/time",
        minimum=0,
        exclusive=True,
    )
    heading: float = param(0.0, "heading of the step and the ramp", unit="rad")
    t0: float = param(0.0, "time the reference starts", unit="time", minimum=0)
    ramp_end: float | None = param(
        None, "time the ramp reaches --speed (needed by --reference ramp)", unit="time"
    )
    waypoints: str | None = param(
        None, "the path of --reference waypoints, 'x,y;x,y;...'", unit="length"
    )
    isolated: str = param(
        "stop",
        "a feedback leader with no neighbours stops or follows u_ref",
        choices=("stop", "reference"),
    )
    dt: float = param(0.05, "recording interval", unit="time", minimum=0, exclusive=True)
    t_final: float = param(100.0, "final time", unit="time", minimum=0, exclusive=True)
    tol: float = param(
        1e-6, "stop when max_i |u_i - u_leader| falls below tol", minimum=0, exclusive=True
    )

    @property
    def s(self) -> float:
        """The sensing radius s = s_over_r · r."""
        return self.s_over_r * self.r

    def _check(self) -> None:
        if self.reference == "ramp":
            if self.ramp_end is None:
                raise ParameterError(
                    "reference='ramp' needs ramp_end (--ramp-end: the time the ramp reaches speed)"
                )
            if not self.ramp_end > self.t0:
                raise ParameterError(
                    f"ramp_end must be > t0={self.t0:g}, got ramp_end={self.ramp_end!r}"
                )
        if self.reference == "waypoints" and not self.waypoints:
            raise ParameterError(
                "reference='waypoints' needs waypoints (--waypoints 'x,y;x,y;...')"
            )


@_system("critical-speed")
class CriticalSpeedParams(Params):
    """The largest step speed a stubborn leader takes without splitting the graph (§5.3).

    Parameters
    ----------
    n : int, default 12
        Number of agents, the leader included, >= 2.
    r : float, default 1.0
        Desired inter-agent distance r (length), > 0.
    s_over_r : float, default 1.5
        Sensing radius over ``r``, > 1: the sensing radius is ``s = s_over_r · r``.
    t_final : float, default 200.0
        Each trial's final time, > 0.
    tol : float, default 1e-5
        Stop a trial once ``max_i ‖u_i − u_leader‖`` falls below it, > 0.
    rel_tol : float, default 0.05
        Bisect the speed to this relative width, in (0, 1).
    compare_centrality : bool, default False
        Also find the critical speed of the most central leaders.
    """

    n: int = param(12, "number of agents, the leader included", minimum=2)
    r: float = _r()
    s_over_r: float = _s_over_r(1.5)
    t_final: float = param(200.0, "each trial's final time", unit="time", minimum=0, exclusive=True)
    tol: float = param(
        1e-5, "stop a trial below this max |u_i - u_leader|", minimum=0, exclusive=True
    )
    rel_tol: float = param(
        0.05, "bisect to this relative width", minimum=0, maximum=1, exclusive=True
    )
    compare_centrality: bool = param(
        False, "also find the critical speed of the most central leaders"
    )


# -- Ch. 6: localization ----------------------------------------------------------------


@_system("localization")
class LocalizationParams(Params):
    """Self-localization from collisions on the circular track (thesis §6.3, eqs. 6.1-6.9).

    Parameters
    ----------
    agents : int, default 45
        Number of robots N, the observed one included, >= 1.
    epsilon : float, default 0.07
        The chain's ``P(i, i) = epsilon / w_i`` (eq. 6.1), > 0.
    steps : int, default 300
        Iterations T, >= 1.
    robot_radius : float, default 0.01
        Footprint radius r (length), > 0: the collision area is ``π (2r)²``.
    thickness : float, default 0.1
        The track's band thickness (length), > 0.
    measurements : {"model", "microscopic"}, default "model"
        Bumps sampled from the mean-field model, or from simulated robots.
    start : {"known", "unknown"}, default "known"
        The filter's prior: the true start cell, or uniform.
    filter_agents : int, default 0
        The N the filter believes, >= 0 (0: the truth, ``agents``).
    filter_epsilon : float, default 0.0
        The epsilon the filter believes, >= 0 (0: the truth, ``epsilon``).

    Examples
    --------
    >>> import distswarm as ds
    >>> p = ds.LocalizationParams(agents=10, steps=50)
    >>> p.system, p.agents, p.measurements
    ('localization', 10, 'model')
    """

    agents: int = param(45, "number of robots N, the observed one included", minimum=1)
    epsilon: float = param(0.07, "P(i, i) = epsilon / w_i, eq. (6.1)", minimum=0, exclusive=True)
    steps: int = param(300, "iterations T", minimum=1)
    robot_radius: float = _robot_radius()
    thickness: float = _thickness()
    measurements: str = param(
        "model",
        "bumps sampled from the mean-field model, or from simulated robots",
        choices=("model", "microscopic"),
    )
    start: str = param(
        "known", "the filter's prior: the true start cell, or uniform", choices=("known", "unknown")
    )
    filter_agents: int = param(0, "N the filter believes (0: the truth)", minimum=0)
    filter_epsilon: float = param(0.0, "epsilon the filter believes (0: the truth)", minimum=0)


# -- Ch. 3: pursuit and avoidance -------------------------------------------------------


@_system("pursuit")
class HijackParams(Params):
    """The MPC pursuer hijacking an avoiding evader (thesis §3.4, Figs. 3.9-3.10).

    Parameters
    ----------
    R_pz : float, default 1.0
        Protected-zone radius ``R_pz`` (length), > 0.
    v_e : float, default 1.0
        The evader's speed (length/time), > 0.
    phi_E : float, default 0.7
        The evader's heading and its desired heading ``φ0``, in radians.
    phi_T : float, default 1.25
        The target heading the pursuer forces, in radians (not ``phi_E`` modulo 2π).
    gain : float, default 2.0
        The evader's heading gain (1/time), > 0.
    omega_e_max : float, default 1.0
        The evader's turn-rate bound (rad/time), > 0.
    margin : float, default 0.05
        The evader inflates ``R_pz`` by ``(1 + margin)``, >= 0.
    policy : str, default "deterministic"
        The evader's avoidance policy, one of :data:`ENCOUNTER_POLICIES`:
        ``"deterministic"``, ``"random-side"``, ``"random-margin"``, ``"random"``
        or ``"orca"``.
    margin_spread : float, default 0.5
        The random-margin policy's spread, >= 0.
    boundary : {"current", "desired"}, default "current"
        Which end of the gap eq. (3.12) steers to: the one closest to the current
        or to the desired heading (``BOUNDARY_RULES``).
    feedforward : bool, default False
        Whether the evader adds the boundary's rate to its heading law (not in
        eq. 3.13).
    v_p : float, default 0.8
        The pursuer's starting speed (length/time), >= 0.
    v_p_max : float, default 1.0
        The pursuer's top speed (length/time), > 0.
    omega_p_max : float, default 2.0
        The pursuer's turn-rate bound (rad/time), > 0.
    start : {"guard", "pose"}, default "guard"
        The pursuer's start: a pose of the guard set C (``guard_distance``,
        ``guard_heading``) or a given pose (``start_x``, ``start_y``,
        ``start_heading``).
    guard_distance : float, default 3.0
        Distance of the guard pose (length), > 0.
    guard_heading : float, default π − 0.5
        Relative heading of the guard pose, in radians.
    start_x : float, default 6.0
        The pursuer's start x (length) where ``start="pose"``.
    start_y : float, default -3.0
        The pursuer's start y (length) where ``start="pose"``.
    start_heading : float, default 0.0
        The pursuer's start heading, in radians, where ``start="pose"``.
    approach : bool, default False
        Approach a pose of C first, then force.
    approach_distance : float, default 3.0
        Distance of the approach target (length), > 0.
    approach_inside : float, default 0.05
        The approach target puts the evader this far inside the cone, in radians, >= 0.
    approach_speed : float, default 0.95
        The approach's top speed as a fraction of ``v_e``, in [0, 1].
    method : {"nlp", "ltv"}, default "ltv"
        The MPC: linear time-varying QPs (real-time: benchmarks/README.md) or
        nonlinear (CasADi/IPOPT).
    qp_solver : {"osqp", "qpoases"}, default "osqp"
        The LTV method's QP solver.
    horizon : int, default 20
        MPC horizon N, in steps, >= 1.
    dt : float, default 0.1
        Control period, > 0.
    t_final : float, default 30.0
        Final time, > 0.
    side : {1, -1}, default 1
        Which side the pursuer forces from.
    weight_heading : float, default 10.0
        MPC weight on the heading error, >= 0.
    weight_du : float, default 1.0
        MPC weight on control changes, >= 0.

    Examples
    --------
    >>> import distswarm as ds
    >>> p = ds.HijackParams(phi_T=1.0, horizon=10)
    >>> p.system, p.method, p.horizon
    ('pursuit', 'ltv', 10)
    """

    R_pz: float = param(
        1.0, "protected-zone radius R_pz", unit="length", minimum=0, exclusive=True, flag="--R-pz"
    )
    v_e: float = param(1.0, "the evader's speed", unit="length/time", minimum=0, exclusive=True)
    phi_E: float = param(
        0.7, "the evader's heading and its desired heading phi_0", unit="rad", flag="--phi-E"
    )
    phi_T: float = param(1.25, "the target heading the pursuer forces", unit="rad", flag="--phi-T")
    gain: float = param(2.0, "the evader's heading gain", unit="1/time", minimum=0, exclusive=True)
    omega_e_max: float = param(
        1.0, "the evader's turn-rate bound", unit="rad/time", minimum=0, exclusive=True
    )
    margin: float = param(0.05, "the evader inflates R_pz by (1 + margin)", minimum=0)
    policy: str = param(
        "deterministic", "the evader's avoidance policy", choices=ENCOUNTER_POLICIES
    )
    margin_spread: float = param(0.5, "the random-margin policy's spread", minimum=0)
    boundary: str = _boundary()
    feedforward: bool = _feedforward()
    v_p: float = param(0.8, "the pursuer's starting speed", unit="length/time", minimum=0)
    v_p_max: float = param(
        1.0, "the pursuer's top speed", unit="length/time", minimum=0, exclusive=True
    )
    omega_p_max: float = param(
        2.0, "the pursuer's turn-rate bound", unit="rad/time", minimum=0, exclusive=True
    )
    start: str = param(
        "guard",
        "the pursuer's start: a pose of the guard set C (guard_*) or a given pose (start_*)",
        choices=("guard", "pose"),
    )
    guard_distance: float = param(
        3.0, "distance of the guard pose", unit="length", minimum=0, exclusive=True
    )
    guard_heading: float = param(math.pi - 0.5, "relative heading of the guard pose", unit="rad")
    start_x: float = param(6.0, "the pursuer's start x (start = pose)", unit="length")
    start_y: float = param(-3.0, "the pursuer's start y (start = pose)", unit="length")
    start_heading: float = param(0.0, "the pursuer's start heading (start = pose)", unit="rad")
    approach: bool = param(False, "approach a pose of C first, then force")
    approach_distance: float = param(
        3.0, "distance of the approach target", unit="length", minimum=0, exclusive=True
    )
    approach_inside: float = param(
        0.05, "the target puts the evader this far inside the cone", unit="rad", minimum=0
    )
    approach_speed: float = param(
        0.95, "the approach's top speed, a fraction of v_e", minimum=0, maximum=1
    )
    method: str = param(
        "ltv",
        "the MPC: linear time-varying QPs (real-time: benchmarks/README.md) or nonlinear "
        "(CasADi/IPOPT)",
        choices=("nlp", "ltv"),
    )
    qp_solver: str = param("osqp", "the LTV method's QP solver", choices=("osqp", "qpoases"))
    horizon: int = param(20, "MPC horizon N, steps", minimum=1)
    dt: float = param(0.1, "control period", unit="time", minimum=0, exclusive=True)
    t_final: float = param(30.0, "final time", unit="time", minimum=0, exclusive=True)
    side: int = param(1, "which side the pursuer forces from: +1 or -1", choices=(1, -1))
    weight_heading: float = param(10.0, "MPC weight on the heading error", minimum=0)
    weight_du: float = param(1.0, "MPC weight on control changes", minimum=0)

    def _check(self) -> None:
        # phi_T = phi_E: the evader's own desired heading, which it flies whenever it is not
        # avoiding (nu = 0, eq. 3.13): a hijack with nothing to force. (No heading is in B_ep
        # for every pose of one pursuer: B_ep is empty when the pursuer is far.)
        if abs(math.remainder(self.phi_T - self.phi_E, 2 * math.pi)) < 1e-9:
            raise ParameterError(
                f"phi_T={self.phi_T!r} equals phi_E={self.phi_E!r} (mod 2 pi): the target is "
                "the evader's own desired heading, which it flies whenever it is not avoiding "
                "(eq. 3.13), so there is nothing to force; give a target other than phi_E"
            )


@_system("avoidance")
class EncounterParams(Params):
    """A random encounter: the evader flies to a goal through straight-line intruders (§3.3).

    Parameters
    ----------
    intruders : int, default 1
        Number of straight-line intruders, each on a collision course, >= 1.
    policy : str, default "deterministic"
        The evader's avoidance policy, one of :data:`ENCOUNTER_POLICIES`:
        ``"deterministic"``, ``"random-side"``, ``"random-margin"``, ``"random"``
        or ``"orca"``.
    boundary : {"current", "desired"}, default "current"
        Which end of the gap eq. (3.12) steers to: the one closest to the current
        or to the desired heading (``BOUNDARY_RULES``).
    feedforward : bool, default False
        Whether the evader adds the boundary's rate to its heading law (not in
        eq. 3.13).
    R_pz : float, default 1.0
        Protected-zone radius ``R_pz`` (length), > 0.
    dt : float, default 0.1
        Control period, > 0.
    t_final : float, default 60.0
        Final time, > 0 (the goal is 40 ``R_pz`` ahead).

    Examples
    --------
    >>> import distswarm as ds
    >>> p = ds.EncounterParams(intruders=3, policy="random-side")
    >>> p.system, p.intruders, p.boundary
    ('avoidance', 3, 'current')
    """

    intruders: int = param(1, "straight-line intruders, each on a collision course", minimum=1)
    policy: str = param(
        "deterministic", "the evader's avoidance policy", choices=ENCOUNTER_POLICIES
    )
    boundary: str = _boundary()
    feedforward: bool = _feedforward()
    R_pz: float = param(
        1.0, "protected-zone radius R_pz", unit="length", minimum=0, exclusive=True, flag="--R-pz"
    )
    dt: float = param(0.1, "control period", unit="time", minimum=0, exclusive=True)
    t_final: float = param(
        60.0, "final time (the goal is 40 R_pz ahead)", unit="time", minimum=0, exclusive=True
    )


# -- Ch. 4 at scale ---------------------------------------------------------------------


@_system("large")
class LargeSwarmParams(Params):
    """The aggregation protocol on a large swarm: Euler steps of eq. (4.6) on the cell grid.

    Parameters
    ----------
    n : int, default 100000
        Number of agents, >= 1.
    r : float, default 1.0
        Desired inter-agent distance r (length), > 0.
    s_over_r : float, default 1.2
        Sensing radius over ``r``, > 1: the sensing radius is ``s = s_over_r · r``.
    mean_degree : float, default 6.0
        The uniform start's expected number of neighbours within s, > 0.
    dt : float, default 0.05
        Euler step, > 0.
    steps : int, default 1000
        Number of Euler steps, >= 1.
    record_every : int, default 10
        Record the metrics every this many steps, >= 1.
    positions_every : int, default 0
        Record positions at every k-th record, >= 0 (0: the first and last only).
    components_every : int, default 0
        Count connected components at every k-th record, >= 0 (0: the first and
        last only).
    tol : float, default 0.0
        Stop once the largest speed falls below it, >= 0 (0: never).
    checkpoint_every : int, default 100
        With ``--out``, checkpoint every this many steps, >= 0 (0: never).

    Examples
    --------
    >>> import distswarm as ds
    >>> p = ds.LargeSwarmParams(n=1000, steps=20)
    >>> p.system, p.n, round(p.s, 6)
    ('large', 1000, 1.2)
    """

    n: int = param(100_000, "number of agents", minimum=1)
    r: float = _r()
    s_over_r: float = _s_over_r(1.2)
    mean_degree: float = param(
        6.0, "the uniform start's expected neighbours within s", minimum=0, exclusive=True
    )
    dt: float = param(0.05, "Euler step", unit="time", minimum=0, exclusive=True)
    steps: int = param(1000, "Euler steps", minimum=1)
    record_every: int = param(10, "record the metrics every this many steps", minimum=1)
    positions_every: int = param(
        0, "record positions at every k-th record (0: the first and last only)", minimum=0
    )
    components_every: int = param(
        0, "count connected components at every k-th record (0: the first and last only)", minimum=0
    )
    tol: float = param(0.0, "stop below this max speed (0: never)", minimum=0)
    checkpoint_every: int = param(
        100, "with --out, checkpoint every this many steps (0: never)", minimum=0
    )

    @property
    def s(self) -> float:
        """The sensing radius s = s_over_r · r."""
        return self.s_over_r * self.r


# -- Ch. 2: the baselines the thesis compares against (not the thesis' own laws) ----------


@_system("consensus")
class ConsensusParams(Params):
    """Linear consensus, thesis eqs. (2.6)-(2.7), on the s-disk graph or on the start's graph.

    Parameters
    ----------
    n : int, default 12
        Number of agents, >= 2.
    r : float, default 1.0
        The length scale of the comparison, > 0: the footprint is ``0.05 r`` (as
        for aggregation).
    s_over_r : float, default 1.2
        Sensing radius over ``r``, > 1: the sensing radius is ``s = s_over_r · r``.
    graph : {"s-disk", "fixed"}, default "s-disk"
        The switching s-disk graph, or the start's s-disk graph kept fixed.
    method : {"continuous", "discrete"}, default "continuous"
        Continuous time, eq. (2.7), with located switches, or its Euler step.
    dt : float, default 0.05
        The discrete step (time), > 0; in continuous time the recording interval.
    t_final : float, default 100.0
        Final time, > 0.
    tol : float, default 1e-6
        Stop when the largest speed ``max_i ‖u_i‖`` falls below it, > 0.
    """

    n: int = param(12, "number of agents", minimum=2)
    r: float = param(
        1.0,
        "the length scale of the comparison: the footprint is 0.05 r (as for aggregation)",
        unit="length",
        minimum=0,
        exclusive=True,
    )
    s_over_r: float = _s_over_r(1.2)
    graph: str = param(
        "s-disk",
        "the switching s-disk graph, or the start's s-disk graph kept fixed",
        choices=("s-disk", "fixed"),
    )
    method: str = param(
        "continuous",
        "continuous time, eq. (2.7), with located switches, or its Euler step",
        choices=("continuous", "discrete"),
    )
    dt: float = _step_dt()
    t_final: float = param(100.0, "final time", unit="time", minimum=0, exclusive=True)
    tol: float = _speed_tol()

    @property
    def s(self) -> float:
        """The sensing radius s = s_over_r · r."""
        return self.s_over_r * self.r


@_system("vicsek")
class VicsekParams(Params):
    """Vicsek et al. (1995): self-driven particles in a periodic box (not the thesis' law).

    Parameters
    ----------
    n : int, default 400
        Number of particles N, >= 1.
    density : float, default 4.0
        Particles per unit area ``ρ = N / L²``, > 0 (it sets the box side L).
    radius : float, default 1.0
        Interaction radius R (length), > 0.
    speed : float, default 0.03
        The particles' constant speed v (length/step), >= 0.
    eta : float, default 2.0
        Noise width η in radians, in [0, 2π]: headings get uniform noise in
        ``[−η/2, η/2]``.
    steps : int, default 2000
        Update steps (dt = 1), >= 1.
    record_every : int, default 10
        Record the order parameter every this many steps, >= 1.
    positions_every : int, default 1
        Keep positions at every k-th record, >= 0 (0: the first and last only).
    backend : {"auto", "numba", "reference"}, default "auto"
        The compiled cell-list step (``"numba"``), the naive O(N²) reference, or
        ``"auto"`` (numba where available).
    """

    n: int = param(400, "number of particles N", minimum=1)
    density: float = param(
        4.0,
        "particles per unit area rho = N / L^2 (sets the box side L)",
        minimum=0,
        exclusive=True,
    )
    radius: float = param(1.0, "interaction radius R", unit="length", minimum=0, exclusive=True)
    speed: float = param(0.03, "the particles' constant speed v", unit="length/step", minimum=0)
    eta: float = param(
        2.0,
        "noise width eta: headings get uniform noise in [-eta/2, eta/2]",
        unit="rad",
        minimum=0,
        maximum=2 * math.pi,
    )
    steps: int = param(2000, "update steps (dt = 1)", minimum=1)
    record_every: int = param(10, "record the order parameter every this many steps", minimum=1)
    positions_every: int = param(
        1, "keep positions at every k-th record (0: the first and last only)", minimum=0
    )
    backend: str = param(
        "auto",
        "the compiled cell-list step (numba), the naive O(N^2) reference, or auto (numba where "
        "available)",
        choices=("auto", "numba", "reference"),
    )


@_system("flocking")
class FlockingParams(Params):
    """Olfati-Saber (2006), Algorithms 1 and 2: double-integrator flocking (not the thesis').

    Parameters
    ----------
    n : int, default 50
        Number of agents, >= 2.
    d : float, default 7.0
        The α-lattice's desired distance d (length), > 0.
    r_over_d : float, default 1.2
        Interaction range over d, > 1: ``r = r_over_d · d`` (the paper's κ = 1.2).
    epsilon : float, default 0.1
        The σ-norm's ε, > 0.
    a : float, default 5.0
        The a of φ, ``0 < a <= b``.
    b : float, default 5.0
        The b of φ, > 0.
    h : float, default 0.2
        The h of the bump function ρ_h, in (0, 1).
    gamma : bool, default True
        Algorithm 2: add the γ-agent's navigational feedback.
    c1 : float, default 0.2
        The γ-agent's position gain c1, > 0.
    c2 : float, optional
        The γ-agent's velocity gain c2, > 0 (default None: ``2 √c1``).
    gamma_speed : float, default 1.0
        The γ-agent's constant speed along x (length/time), >= 0.
    spread : float, default 20.0
        Standard deviation of the Gaussian start positions (length), > 0.
    start : {"random", "connected"}, default "random"
        Gaussian positions with velocities uniform in ``[−2, −1]²`` (the
        paper's), or a random connected start at rest (the comparison study's).
    dt : float, default 0.01
        Integration step (semi-implicit Euler), > 0.
    t_final : float, default 60.0
        Final time, > 0.
    record_every : int, default 20
        Record every this many steps, >= 1.
    """

    n: int = param(50, "number of agents", minimum=2)
    d: float = param(
        7.0, "the alpha-lattice's desired distance d", unit="length", minimum=0, exclusive=True
    )
    r_over_d: float = param(
        1.2,
        "interaction range over d: r = r_over_d * d (the paper's kappa = 1.2)",
        minimum=1,
        exclusive=True,
    )
    epsilon: float = param(0.1, "the sigma-norm's epsilon", minimum=0, exclusive=True)
    a: float = param(5.0, "phi's a (0 < a <= b)", minimum=0, exclusive=True)
    b: float = param(5.0, "phi's b", minimum=0, exclusive=True)
    h: float = param(
        0.2, "the bump function rho_h's h, in (0, 1)", minimum=0, maximum=1, exclusive=True
    )
    gamma: bool = param(True, "Algorithm 2: add the gamma-agent's navigational feedback")
    c1: float = param(0.2, "gamma-agent position gain c1", minimum=0, exclusive=True)
    c2: float | None = param(None, "gamma-agent velocity gain c2 (none: 2 sqrt(c1))")
    gamma_speed: float = param(
        1.0, "the gamma-agent's constant speed along x", unit="length/time", minimum=0
    )
    spread: float = param(
        20.0,
        "standard deviation of the Gaussian start positions",
        unit="length",
        minimum=0,
        exclusive=True,
    )
    start: str = param(
        "random",
        "Gaussian positions with velocities uniform in [-2, -1]^2 (the paper's), or a random "
        "connected start at rest (the comparison study's)",
        choices=("random", "connected"),
    )
    dt: float = param(
        0.01, "integration step (semi-implicit Euler)", unit="time", minimum=0, exclusive=True
    )
    t_final: float = param(60.0, "final time", unit="time", minimum=0, exclusive=True)
    record_every: int = param(20, "record every this many steps", minimum=1)

    @property
    def r(self) -> float:
        """The interaction range r = r_over_d · d."""
        return self.r_over_d * self.d

    def _check(self) -> None:
        if not self.a <= self.b:
            raise ParameterError(f"a must be <= b={self.b:g}, got a={self.a!r}")
        if self.c2 is not None and not self.c2 > 0:
            raise ParameterError(f"c2 must be > 0, got c2={self.c2!r}")


@_system("guidance")
class GuidanceParams(Params):
    """Probabilistic guidance, thesis eqs. (2.2)-(2.5): a Metropolis-Hastings chain over bins.

    Parameters
    ----------
    agents : int, default 10000
        Number of agents N, >= 1.
    rows : int, default 10
        Bins down the grid, >= 1.
    cols : int, default 10
        Bins across the grid, >= 2.
    target : {"ring", "blob", "uniform"}, default "ring"
        The target distribution π over the bins.
    keep_out : {"none", "wall"}, default "wall"
        Keep-out bins: none, or a wall over the middle half of the middle column.
    start : {"corner", "uniform"}, default "corner"
        Every agent in the bottom-left bin, or uniform over the allowed bins.
    laziness : float, default 0.0
        Extra probability l of proposing to stay, ``0 <= l < 1``:
        ``K = (1 − l) K + l I``.
    steps : int, default 400
        Chain steps, >= 1.
    remove_at : int, default 0
        Remove the agents in the top half of the grid at this step, ``< steps``
        (0: never).
    """

    agents: int = param(10_000, "number of agents N", minimum=1)
    rows: int = param(10, "bins down the grid", minimum=1)
    cols: int = param(10, "bins across the grid", minimum=2)
    target: str = param(
        "ring", "the target distribution pi over the bins", choices=("ring", "blob", "uniform")
    )
    keep_out: str = param(
        "wall",
        "keep-out bins: none, or a wall over the middle half of the middle column",
        choices=("none", "wall"),
    )
    start: str = param(
        "corner",
        "every agent in the bottom-left bin, or uniform over the allowed bins",
        choices=("corner", "uniform"),
    )
    laziness: float = param(
        0.0,
        "extra probability of proposing to stay: K = (1 - l) K + l I, 0 <= l < 1",
        minimum=0,
    )
    steps: int = param(400, "chain steps", minimum=1)
    remove_at: int = param(
        0, "remove the agents in the top half of the grid at this step (0: never)", minimum=0
    )

    def _check(self) -> None:
        if not self.laziness < 1:
            raise ParameterError(f"laziness must be < 1, got laziness={self.laziness!r}")
        if self.remove_at >= self.steps:
            raise ParameterError(
                f"remove_at must be < steps={self.steps}, got remove_at={self.remove_at!r}"
            )


@_system("track-guidance")
class TrackGuidanceParams(Params):
    """Probabilistic guidance on the Ch. 6 track, each agent acting on its PMAP estimate of
    its cell from bumps (eqs. 6.1-6.9) instead of a position fix (§2.4.2): beyond the thesis.

    Parameters
    ----------
    agents : int, default 45
        Number of robots N, >= 2.
    steps : int, default 300
        Chain steps, >= 1.
    concentration : float, default 1.0
        The c of the target ``π_j ∝ exp(c cos(2π j / M))``, >= 0: mass around cell 0.
    slip : float, default 0.1
        Probability that a commanded move is not made (the agent stays), in [0, 1).
    robot_radius : float, default 0.01
        Footprint radius r (length), > 0: the collision area is ``π (2r)²``.
    thickness : float, default 0.1
        The track's band thickness (length), > 0.
    occupancy : {"chain", "uniform", "swarm"}, default "chain"
        The occupancy each filter expects: the chain's density ``Mᵗ x0`` (eq. 2.5),
        uniform, or the swarm's true histogram (an oracle: a bound, not a law).
    """

    agents: int = param(45, "number of robots N", minimum=2)
    steps: int = param(300, "chain steps", minimum=1)
    concentration: float = param(
        1.0,
        "target pi_j proportional to exp(c cos(2 pi j / M)): mass around cell 0",
        minimum=0,
    )
    slip: float = param(
        0.1,
        "probability that a commanded move is not made (the agent stays)",
        minimum=0,
        maximum=1,
    )
    robot_radius: float = _robot_radius()
    thickness: float = _thickness()
    occupancy: str = param(
        "chain",
        "the occupancy each filter expects: the chain's density M^t x0 (eq. 2.5), uniform, "
        "or the swarm's true histogram (an oracle: a bound, not a law)",
        choices=("chain", "uniform", "swarm"),
    )

    def _check(self) -> None:
        if not self.slip < 1:
            raise ParameterError(f"slip must be < 1, got slip={self.slip!r}")


#: The laws of the comparison study (issue 16, item 6): the thesis' protocol and the
#: Ch. 2 baselines that run from the same start with the same sensing range.
COMPARISON_METHODS = ("aggregation", "consensus", "flocking", "flocking-gamma")


@_system("comparison")
class ComparisonParams(Params):
    """One run of the comparison study: a law from the aggregation runs' random connected
    start, with the same sensing range and footprint (not a system with a run file).

    Parameters
    ----------
    n : int, default 12
        Number of agents, >= 2.
    method : {"aggregation", "consensus", "flocking", "flocking-gamma"}, default "aggregation"
        The law: aggregation (eq. 4.6), consensus (eq. 2.6), Olfati-Saber's
        Algorithm 1, or Algorithm 2 (a γ-agent at rest at the start's centroid).
    s_over_r : float, default 1.2
        Sensing radius over ``r``, > 1: the sensing radius is ``s = s_over_r · r``.
    t_final : float, default 100.0
        Final time, > 0.
    dt : float, default 0.05
        Euler step of the single integrators, > 0 (flocking: ``dt / 5``).
    record_dt : float, default 0.5
        The metrics' sampling interval, > 0.
    """

    n: int = param(12, "number of agents", minimum=2)
    method: str = param(
        "aggregation",
        "the law: aggregation (eq. 4.6), consensus (eq. 2.6), Olfati-Saber's Algorithm 1, "
        "or Algorithm 2 (a gamma-agent at rest at the start's centroid)",
        choices=COMPARISON_METHODS,
    )
    s_over_r: float = _s_over_r(1.2)
    t_final: float = param(100.0, "final time", unit="time", minimum=0, exclusive=True)
    dt: float = param(
        0.05,
        "Euler step of the single integrators (flocking: dt / 5)",
        unit="time",
        minimum=0,
        exclusive=True,
    )
    record_dt: float = param(
        0.5, "the metrics' sampling interval", unit="time", minimum=0, exclusive=True
    )


# -- the Robotarium (issue 19) -----------------------------------------------------------


@_system("aggregation")
class RobotariumAggregationParams(Params):
    """The aggregation protocol (thesis eqs. 4.4-4.6) on the Robotarium's GRITSbots, in
    metres and seconds: each robot's single-integrator input is ``gain`` times the
    protocol's field from the relative positions of the robots within s, mapped to
    unicycle inputs at a point ``projection`` ahead of the robot and saturated within the
    wheels' limits (:mod:`distswarm.robotarium`). Not a ``distswarm run`` system."""

    n: int = param(10, "number of robots", minimum=2, maximum=50)
    r: float = param(0.3, "desired inter-robot distance r", unit="m", minimum=0, exclusive=True)
    s_over_r: float = _s_over_r(1.5)
    gain: float = param(
        1.0,
        "the time scale: a robot's velocity is gain x the protocol's field (eq. 4.6)",
        unit="1/s",
        minimum=0,
        exclusive=True,
    )
    iterations: int = param(1500, "simulator steps of 0.033 s", minimum=1)
    spacing: float = param(
        0.8,
        "the start lattice's spacing over s (< 1: a connected start)",
        minimum=0,
        exclusive=True,
    )
    projection: float = _projection()
    barrier: bool = param(False, "apply the simulator's unicycle barrier certificate too")

    @property
    def s(self) -> float:
        """The sensing radius s = s_over_r · r, m."""
        return self.s_over_r * self.r


@_system("leader-follower")
class RobotariumLeaderParams(RobotariumAggregationParams):
    """A leader driving the swarm on the GRITSbots (thesis §5.3: eqs. 5.2, 5.6, 5.12): the
    followers run the aggregation protocol, the leader its law on a reference that walks
    ``waypoints`` (relative to its start) at ``speed``, both in the law's time τ = gain·t
    (:mod:`distswarm.robotarium`). Not a ``distswarm run`` system."""

    iterations: int = param(1800, "simulator steps of 0.033 s", minimum=1)
    mode: str = param(
        "stubborn",
        "mixed-input leader (eq. 5.2), stubborn (eq. 5.6) or distance feedback (eqs. 5.10-5.12)",
        choices=LEADER_MODES,
    )
    leader: int = param(0, "the leader's index", minimum=0)
    waypoints: str = param(
        "0,0;-0.5,0;-0.5,-0.3",
        "the reference's path 'x,y;x,y;...', relative to the leader's start",
        unit="m",
    )
    speed: float = param(
        0.03,
        "the reference's speed along the path",
        unit="m per unit of τ",
        minimum=0,
        exclusive=True,
    )
    t0: float = param(2.0, "when the reference starts", unit="τ", minimum=0)


@_system("avoidance")
class RobotariumAvoidanceParams(Params):
    """Collision-cone avoidance between the GRITSbots (thesis §3.2: eqs. 3.10-3.13): ``n``
    robots on a circle, each driving to the opposite point at constant speed with the
    evader's heading law, no mapping (the robots are unicycles)
    (:mod:`distswarm.robotarium`). Not a ``distswarm run`` system."""

    n: int = param(6, "number of robots", minimum=2, maximum=50)
    radius: float = param(
        0.7,
        "radius of the circle they start on, goals opposite",
        unit="m",
        minimum=0,
        exclusive=True,
    )
    speed: float = param(0.1, "every robot's constant speed", unit="m/s", minimum=0, exclusive=True)
    R_pz: float = param(0.2, "protected-zone radius R_pz", unit="m", minimum=0, exclusive=True)
    margin: float = param(0.1, "the evader inflates R_pz by (1 + margin)", minimum=0)
    gain: float = param(
        2.0, "the heading gain of eq. (3.13)", unit="1/s", minimum=0, exclusive=True
    )
    policy: str = param(
        "deterministic",
        "how the conflict is resolved (§3.6's countermeasures)",
        choices=ENCOUNTER_POLICIES,
    )
    iterations: int = param(900, "simulator steps of 0.033 s", minimum=1)


@_system("localization")
class RobotariumLocalizationParams(Params):
    """Self-localization from collisions (thesis §6.3, eqs. 6.1-6.9) on the GRITSbots: the
    ten-cell track of §6.3.1 as a ring on the arena (each cell's share of the ring is its
    width's share of the thesis' track), ``n`` robots moving between cells by P (eq. 6.4)
    one step every ``step_iterations``, a bump when two robots' centres come within
    ``bump_distance`` (beyond the 0.11 m at which they would collide), and the HMM filter
    of eq. (6.8) on each robot, from its own bumps only (:mod:`distswarm.robotarium`).
    Not a ``distswarm run`` system."""

    n: int = param(8, "number of robots N, the filter's N too", minimum=2, maximum=50)
    epsilon: float = param(
        0.07,
        "P(i, i) = epsilon / w_i on the thesis' widths w (§6.3.1)",
        minimum=0,
        exclusive=True,
    )
    steps: int = param(50, "steps T of the chain (eq. 6.4)", minimum=1)
    step_iterations: int = param(360, "simulator steps of 0.033 s per step of the chain", minimum=1)
    radius: float = param(0.6, "the ring's middle radius", unit="m", minimum=0, exclusive=True)
    thickness: float = param(0.5, "the ring's width", unit="m", minimum=0, exclusive=True)
    bump_distance: float = param(
        0.25,
        "a bump: another robot's centre within this (the collision area pi d^2, eq. 6.2)",
        unit="m",
        minimum=0,
        exclusive=True,
    )
    start: str = param(
        "known",
        "each filter's prior: its true start cell, or uniform",
        choices=("known", "unknown"),
    )
    gain: float = param(
        1.0,
        "gain of each robot's drive to its point in its cell",
        unit="1/s",
        minimum=0,
        exclusive=True,
    )
    projection: float = _projection()
    barrier: bool = param(True, "apply the simulator's unicycle barrier certificate")

    @property
    def iterations(self) -> int:
        """Simulator steps: ``steps · step_iterations``."""
        return self.steps * self.step_iterations


#: Every system's parameter class by its name (``distswarm run <name>``).
SYSTEMS: dict[str, type[Params]] = {
    c.system: c
    for c in (
        AggregationParams,
        LeaderFollowerParams,
        LocalizationParams,
        HijackParams,
        EncounterParams,
        LargeSwarmParams,
        ConsensusParams,
        VicsekParams,
        FlockingParams,
        GuidanceParams,
        TrackGuidanceParams,
    )
}

#: Fields added after files were first written, with the value a file without them meant
#: (what those runs used): read by :func:`distswarm.load`, never a default for new runs.
#: The evader's boundary rule was ``"desired"`` until 0.1.0's files of 2026-12-15.
ADDED_FIELDS: dict[str, dict] = {
    "pursuit": {"boundary": "desired", "feedforward": False},
    "avoidance": {"boundary": "desired", "feedforward": False},
}
