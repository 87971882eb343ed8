"""The mutation check (issue 18, item 4): each chapter's core law, broken, makes at
least one of that chapter's claims fail (``docs/mutation_check.py``, which writes
``docs/mutations.md``)."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

_spec = importlib.util.spec_from_file_location(
    "mutation_check", Path(__file__).resolve().parents[1] / "docs" / "mutation_check.py"
)
mutation_check = importlib.util.module_from_spec(_spec)
sys.modules["mutation_check"] = mutation_check  # (its dataclass looks its module up)
_spec.loader.exec_module(mutation_check)


@pytest.mark.parametrize("mutation", mutation_check.MUTATIONS, ids=lambda m: m.chapter)
def test_each_chapters_claims_catch_a_broken_law(mutation):
    row = mutation_check.check(mutation)
    assert row["caught"], f"{mutation.chapter}: no claim fails when {mutation.change}"


def test_the_patches_are_undone():
    """After a check the law is the law again: its claims hold as before."""
    m = mutation_check.MUTATIONS[4]  # consensus: quick
    before = m.claims()
    mutation_check.check(m)
    assert m.claims() == before
