"""Names that moved: the old path keeps working, with a DeprecationWarning naming the new."""

from __future__ import annotations

import importlib
import warnings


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
