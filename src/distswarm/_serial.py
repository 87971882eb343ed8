"""Behaviours, potentials and reference signals as JSON-ready dictionaries.

A recorded run names the objects it was made with, so that its figures and
claims regenerate from the file alone. An object serialises as
``{"type": "module:QualName", "args": {...}}``: the arguments of its class's
``__init__``, read back from the attributes of the same name (the convention
of scikit-learn's ``get_params``), or from its ``_init_args()`` where a class
stores them under other names (used only by objects whose ``__init__`` is that
class's: a subclass with its own ``__init__`` is read by the convention).
Values are JSON scalars, lists (from arrays and tuples) and nested
serialisable objects.

Rebuilding calls the named class with those arguments, and only a subclass
of :class:`Serialisable` (distswarm's :class:`~distswarm.behaviors.Behavior`,
:class:`~distswarm.potentials.PairPotential` and
:class:`~distswarm.behaviors.Reference`, and yours) that is already loaded,
or one of distswarm's own modules: a file never makes distswarm import a
module it names, nor call anything else. Your class rebuilds once its module
is imported (``import mypotentials`` before :func:`distswarm.load`); one
defined in a script (``__main__``) rebuilds in that script only, and the
error says so elsewhere. JSON turns tuples into lists, and the arguments
are read back as the attributes hold them: a class that stores a transformed
value under an argument's name defines ``_init_args()``.
"""

from __future__ import annotations

import ast
import importlib
import inspect
import math
import sys

from .errors import ParameterError

__all__ = [
    "Serialisable",
    "SerialisationError",
    "from_repr",
    "from_spec",
    "spec_or_error",
    "to_spec",
]


class SerialisationError(ParameterError):
    """An object that cannot be written as, or rebuilt from, a dictionary."""


class Serialisable:
    """A class whose objects write themselves as a dictionary and rebuild from one."""

    def to_dict(self) -> dict:
        """``{"type": "module:QualName", "args": {...}}``, JSON-ready.

        Returns
        -------
        dict
            ``type``, the class as ``"module:QualName"``, and ``args``, each ``__init__``
            argument by name in its JSON form (a nested object as its own dict).

        Raises
        ------
        SerialisationError
            If an ``__init__`` argument is not kept under its own name (define
            ``_init_args()`` then) or has no JSON form.

        Examples
        --------
        >>> import distswarm as ds
        >>> ds.Aggregation(r=1.0, s=1.2).to_dict()["args"]
        {'r': 1.0, 's': 1.2}
        """
        return to_spec(self)

    @classmethod
    def from_dict(cls, spec: dict):
        """Rebuild an object from :meth:`to_dict`'s dictionary; it must be a ``cls``.

        Parameters
        ----------
        spec : dict
            What :meth:`to_dict` returned (or its JSON read back).

        Returns
        -------
        object
            A new instance equal in its arguments to the one ``spec`` came from.

        Raises
        ------
        SerialisationError
            If ``spec`` names a class that is not ``cls`` (or a subclass), or cannot be
            imported.
        """
        obj = from_spec(spec)
        if not isinstance(obj, cls):
            raise SerialisationError(f"{spec['type']} is not a {cls.__name__}")
        return obj


def _encode(name: str, value, owner: str):
    if value is None or isinstance(value, bool | int | str):
        return value
    if isinstance(value, float):
        if not math.isfinite(value):
            return {"float": repr(value)}  # JSON has no inf/NaN; keep them exactly
        return value
    if hasattr(value, "dtype") and hasattr(value, "tolist"):  # NumPy scalar or array
        return _encode(name, value.tolist(), owner)
    if isinstance(value, list | tuple):
        return [_encode(name, v, owner) for v in value]
    if isinstance(value, Serialisable):
        return to_spec(value)
    raise SerialisationError(
        f"{owner}: argument {name!r} holds a {type(value).__name__}, which has no "
        "JSON form (numbers, strings, lists and distswarm behaviours, potentials and "
        "references serialise)"
    )


def _decode(value):
    if isinstance(value, list):
        return [_decode(v) for v in value]
    if isinstance(value, dict):
        if set(value) == {"float"}:
            return float(value["float"])
        if "type" in value:
            return from_spec(value)
        return {k: _decode(v) for k, v in value.items()}
    return value


def _init_args(obj) -> dict:
    """``obj``'s constructor arguments, read from the attributes named after them."""
    cls = type(obj)
    owner = cls.__qualname__
    out = {}
    for p in list(inspect.signature(cls.__init__).parameters.values())[1:]:
        if p.kind in (p.VAR_POSITIONAL, p.VAR_KEYWORD, p.POSITIONAL_ONLY):
            kind = {p.VAR_POSITIONAL: "*", p.VAR_KEYWORD: "**", p.POSITIONAL_ONLY: ""}[p.kind]
            raise SerialisationError(
                f"{owner} takes {kind}{p.name}"
                + (" (positional-only)" if p.kind is p.POSITIONAL_ONLY else "")
                + ", which cannot be read back by name: define _init_args() returning "
                "keyword arguments that rebuild it"
            )
        if inspect.ismethod(getattr(obj, p.name, None)):
            raise SerialisationError(
                f"{owner} takes {p.name!r}, but {p.name!r} is a method of it, not the value "
                "given: define _init_args() returning the arguments"
            )
        if not hasattr(obj, p.name):
            raise SerialisationError(
                f"{owner} takes {p.name!r} but keeps no attribute {p.name!r}: store each "
                "__init__ argument under its own name (self.<name> = <name>), or define "
                "_init_args() returning them, so that runs with it can be rebuilt"
            )
        out[p.name] = getattr(obj, p.name)
    return out


def to_spec(obj) -> dict:
    """``obj`` as ``{"type": "module:QualName", "args": {...}}``.

    Raises
    ------
    SerialisationError
        If an argument cannot be read back or has no JSON form.
    """
    cls = type(obj)
    owner = cls.__qualname__
    args = None
    for klass in cls.__mro__:  # an _init_args() speaks only for the __init__ beside it
        if "_init_args" in vars(klass):
            if klass.__init__ is cls.__init__:
                args = obj._init_args()
            break
    if args is None:
        args = _init_args(obj)
    return {
        "type": f"{cls.__module__}:{cls.__qualname__}",
        "args": {k: _encode(k, v, owner) for k, v in args.items()},
    }


def from_spec(spec: dict):
    """Rebuild the object :func:`to_spec` described.

    Raises
    ------
    SerialisationError
        If the class cannot be imported, is not a behaviour, potential or
        reference, or refuses the arguments.
    """
    if not isinstance(spec, dict) or not isinstance(spec.get("type"), str):
        raise SerialisationError(f"not a serialised object: {spec!r}")
    if "error" in spec:
        raise SerialisationError(
            f"{spec['type']} was recorded without its arguments: {spec['error']}"
        )
    module, _, qualname = spec["type"].partition(":")
    mod = sys.modules.get(module)
    if mod is None and _is_distswarm_module(module):
        try:
            mod = importlib.import_module(module)  # distswarm's own: safe to import
        except ImportError as exc:
            raise SerialisationError(f"cannot import {spec['type']}: {exc}") from None
    obj = mod
    for part in qualname.split(".") if mod is not None else ():
        obj = getattr(obj, part, None)
    if (
        mod is not None
        and obj is not None
        and not (isinstance(obj, type) and issubclass(obj, Serialisable))
    ):
        raise SerialisationError(
            f"{spec['type']} is not a distswarm behaviour, potential or reference: not rebuilt"
        )
    if obj is None:
        if module == "__main__":
            raise SerialisationError(
                f"{qualname} was defined in a script (__main__), so it rebuilds only in that "
                "script: define it in an importable module and import it before loading"
            )
        if _is_distswarm_module(module):
            raise SerialisationError(f"{spec['type']}: no such class in distswarm")
        raise SerialisationError(
            f"{spec['type']} is not loaded, and distswarm does not import the modules a file "
            f"names: import {module} first if you trust it (it must define a subclass of a "
            "distswarm behaviour, potential or reference)"
        )
    args = {k: _decode(v) for k, v in spec.get("args", {}).items()}
    try:
        return obj(**args)
    except TypeError as exc:
        raise SerialisationError(f"{spec['type']} refused its recorded arguments: {exc}") from None


def _is_distswarm_module(module: str) -> bool:
    parts = module.split(".")
    return parts[0] == "distswarm" and "__main__" not in parts


def spec_or_error(obj) -> dict:
    """:func:`to_spec`, or ``{"type": ..., "error": why}`` where it cannot serialise.

    For provenance: a run never fails because its behaviour has no JSON form;
    the file says why it cannot be rebuilt.
    """
    try:
        return to_spec(obj)
    except SerialisationError as exc:
        cls = type(obj)
        return {"type": f"{cls.__module__}:{cls.__qualname__}", "error": str(exc)}


def from_repr(text: str, namespace: dict):
    """Rebuild an object from a ``repr`` of nested constructor calls (format-1 files).

    Only calls of the classes in ``namespace`` with literal arguments are
    evaluated; anything else is refused.
    """

    def ev(node):
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name):
            if node.func.id not in namespace:
                raise SerialisationError(f"cannot rebuild {text!r}")
            return namespace[node.func.id](
                *[ev(a) for a in node.args], **{k.arg: ev(k.value) for k in node.keywords}
            )
        return ast.literal_eval(node)

    try:
        return ev(ast.parse(text, mode="eval").body)
    except (SyntaxError, ValueError, TypeError) as exc:
        raise SerialisationError(f"cannot rebuild {text!r}: {exc}") from None
