"""The public API's docstrings, validated by numpydoc and run as doctests (issue 18).

The public API is every function and class a public module lists in ``__all__``, with
the public methods and properties of those classes. Each must pass numpydoc's own
validator (:func:`numpydoc.validate.validate`) on the checks in :data:`ENFORCED`: a
summary, a ``Parameters`` section naming each parameter of the signature with a type
and a description, a ``Returns`` (or ``Yields``) section where the code returns a
value. The style checks (an infinitive summary, See Also, an extended summary) are
left out. The names of the top-level core (``distswarm.__all__``) carry an
``Examples`` section, and every ``>>>`` example in a public module runs here.

Run as a script to list what fails under a prefix::

    python tests/test_docstrings.py distswarm.behaviors
"""

from __future__ import annotations

import doctest
import importlib
import inspect
import pkgutil
import sys
import warnings
from enum import Enum

import numpy as np
import pytest

import distswarm

# numpydoc's check codes held to (numpydoc.validate.ERROR_MSGS lists them all)
ENFORCED = frozenset(
    {
        "GL08",  # no docstring
        "SS01",  # no summary
        "SS02",  # summary does not start with a capital
        "SS03",  # summary does not end with a period
        "SS04",  # summary has leading whitespace
        "PR01",  # a parameter of the signature not documented
        "PR02",  # a documented parameter not in the signature
        "PR03",  # parameters in another order than the signature's
        "PR04",  # a parameter with no type
        "PR05",  # a type ending in a period
        "PR07",  # a parameter with no description
        "PR08",  # a description not starting with a capital
        "PR09",  # a description not ending with a period
        "PR10",  # ``name:type`` without the space
        "RT01",  # returns a value and has no Returns section
        "RT02",  # a Returns line that names the type only when it should
        "RT03",  # a return value with no description
        "RT04",  # a return description not starting with a capital
        "RT05",  # a return description not ending with a period
        "YD01",  # yields and has no Yields section
    }
)


PARAMETER_CHECKS = frozenset({"PR01", "PR02", "PR03"})


def _resolve(dotted: str):
    """The object a dotted name of :func:`public_objects` names."""
    from numpydoc.validate import Validator

    return Validator._load_obj(dotted)


def public_modules() -> list[str]:
    """The public modules: no path part after ``distswarm`` starts with ``_``."""
    names = ["distswarm"]
    for info in pkgutil.walk_packages(distswarm.__path__, "distswarm."):
        if not any(part.startswith("_") for part in info.name.split(".")[1:]):
            names.append(info.name)
    return names


def public_objects() -> list[str]:
    """Dotted names of the public API: functions and classes in a public ``__all__``,
    where they are defined, and the public methods and properties of those classes."""
    found: set[str] = set()
    for modname in public_modules():
        mod = importlib.import_module(modname)
        for name in getattr(mod, "__all__", []):
            obj = getattr(mod, name)
            if not (inspect.isfunction(obj) or inspect.isclass(obj)):
                continue
            home = getattr(obj, "__module__", "") or ""
            if home != "distswarm" and not home.startswith("distswarm."):
                continue
            found.add(f"{home}.{obj.__qualname__}")
            if not inspect.isclass(obj):
                continue
            # its public methods and properties, those it inherits from distswarm's own
            # (private) bases included, each named where it is defined
            for base in obj.__mro__:
                where = getattr(base, "__module__", "") or ""
                if not where.startswith("distswarm"):
                    continue
                for attr, value in vars(base).items():
                    if attr.startswith("_"):
                        continue
                    if inspect.isfunction(value) or isinstance(
                        value, (property, classmethod, staticmethod)
                    ):
                        found.add(f"{where}.{base.__qualname__}.{attr}")
    return sorted(found)


def example_modules() -> list[str]:
    """The modules whose examples run: the public ones and the private homes of public
    objects (a re-export's examples live where it is defined)."""
    modules = set(public_modules())
    for name in public_objects():
        parts = name.split(".")
        for k in range(len(parts) - 1, 0, -1):
            mod = ".".join(parts[:k])
            if mod in sys.modules:
                modules.add(mod)
                break
    return sorted(modules)


def failures(prefix: str = "distswarm") -> list[str]:
    """Each enforced numpydoc error under ``prefix``, one line per error."""
    from numpydoc.validate import validate

    out = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # numpydoc's remarks on sections it does not know
        for name in public_objects():
            if not name.startswith(prefix):
                continue
            obj = _resolve(name)
            # an enumeration's call signature is Enum's own machinery, and differs
            # between Python versions: its docstring documents ``value`` only
            skip = PARAMETER_CHECKS if inspect.isclass(obj) and issubclass(obj, Enum) else ()
            for code, message in validate(name)["errors"]:
                if code in ENFORCED and code not in skip:
                    out.append(f"{name}: {code} {message}")
    return out


def test_the_public_api_is_found():
    names = public_objects()
    assert len(names) > 400  # 486 when this test was written
    assert "distswarm.sim.runner.simulate" in names
    assert "distswarm.records.RecordedRun.save" in names


def test_every_public_docstring_passes_numpydoc_validation():
    bad = failures()
    assert not bad, f"{len(bad)} numpydoc errors:\n" + "\n".join(bad)


def test_the_validator_sees_a_missing_parameter():
    """The check can fail: an undocumented parameter and a missing Returns are caught."""
    from numpydoc.validate import get_doc_object, validate

    def add(x, y):
        """Add two numbers.

        Parameters
        ----------
        x : float
            The first.
        """
        return x + y

    codes = {code for code, _ in validate(get_doc_object(add))["errors"]}
    assert {"PR01", "RT01"} <= codes & ENFORCED


@pytest.mark.parametrize("name", [n for n in distswarm.__all__ if not n.startswith("_")])
def test_every_core_name_has_an_example(name):
    from numpydoc.docscrape import ClassDoc, FunctionDoc

    obj = getattr(distswarm, name)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        doc = ClassDoc(obj) if inspect.isclass(obj) else FunctionDoc(obj)
    assert "".join(doc["Examples"]).count(">>>") >= 1, name


def run_examples(mod, name: str) -> doctest.TestResults:
    """Run the ``>>>`` examples of the objects defined in ``mod`` (the finder keeps to
    them: a re-export runs at its home)."""
    finder = doctest.DocTestFinder(exclude_empty=True)
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    with np.printoptions(legacy="1.25"):
        for t in finder.find(mod, name):
            if t.examples:
                runner.run(t, clear_globs=True, out=lambda text: None)
    return runner.summarize(verbose=False)


@pytest.mark.parametrize("modname", example_modules())
def test_docstring_examples_run(modname):
    result = run_examples(importlib.import_module(modname), modname)
    assert result.failed == 0, f"{result.failed} of {result.attempted} examples failed"


def test_a_wrong_example_fails():
    """The check can fail: an example whose printed output is wrong is counted."""
    import types

    mod = types.ModuleType("fake")
    source = 'def f():\n    """Two.\n\n    >>> 1 + 1\n    3\n    >>> 2 + 2\n    4\n    """\n'
    exec(compile(source, "fake.py", "exec"), mod.__dict__)
    assert run_examples(mod, "fake") == (1, 2)


if __name__ == "__main__":
    prefix = sys.argv[1] if len(sys.argv) > 1 else "distswarm"
    lines = failures(prefix)
    print("\n".join(lines))
    print(f"{len(lines)} errors under {prefix}", file=sys.stderr)
