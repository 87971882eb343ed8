"""Module ``__getattr__`` factories (PEP 562): names loaded on first use, and names that
moved (the old path keeps working, with a DeprecationWarning naming the new)."""

from __future__ import annotations

import importlib
import importlib.util
import warnings


def lazy(package: str, names: dict[str, str]):
    """A package ``__getattr__`` loading each of ``names`` (name -> relative submodule)
    from its submodule on first use, and any other submodule as an attribute
    (``distswarm.sim.large``); other names raise AttributeError."""

    def __getattr__(name: str):
        if name in names:
            return getattr(importlib.import_module(names[name], package), name)
        if not name.startswith("_") and importlib.util.find_spec(f"{package}.{name}") is not None:
            return importlib.import_module(f".{name}", package)
        raise AttributeError(f"module {package!r} has no attribute {name!r}")

    return __getattr__


def moved(module: str, names: dict[str, str], *, until: str = "0.3"):
    """A module ``__getattr__`` (PEP 562) serving ``names`` (name -> new module) from their
    new home with a :class:`DeprecationWarning`; other names raise AttributeError."""

    def __getattr__(name: str):
        if name in names:
            warnings.warn(
                f"{module}.{name} moved to {names[name]}.{name}; the old name goes in {until}",
                DeprecationWarning,
                stacklevel=2,
            )
            return getattr(importlib.import_module(names[name]), name)
        raise AttributeError(f"module {module!r} has no attribute {name!r}")

    return __getattr__
