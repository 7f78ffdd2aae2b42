"""Warnings told apart by their kind, never by their words."""

import pickle
import re

import pytest

from flightplan_gis.said import Kind, Said, without
from tests.conftest import ROOT


def test_a_warning_is_its_words_and_carries_its_kind():
    w = Said("the overlap promise (...) is kept on 98.0 % of the area", Kind.PROMISE_SHORT)
    assert w == "the overlap promise (...) is kept on 98.0 % of the area" and isinstance(w, str)
    assert w.kind is Kind.PROMISE_SHORT and pickle.loads(pickle.dumps(w)).kind is Kind.PROMISE_SHORT
    other = "the 48.0 min flight is not split into batteries"
    assert without((w, other), Kind.PROMISE_SHORT) == (other,)
    assert without((w, other), Kind.HIGH_ABOVE) == (w, other)


def test_the_library_filters_no_warning_by_its_words():
    """Before, the ground fit dropped the layout's warnings by how they began (startswith):
    a reworded warning would have stayed beside its replacement."""
    pattern = re.compile(r"warnings\s+if\s+not\s+\w+\.startswith|\bw\.startswith\(")
    found = [
        f"{p.relative_to(ROOT)}:{n}"
        for p in (ROOT / "flightplan_gis").rglob("*.py")
        for n, line in enumerate(p.read_text().splitlines(), 1)
        if pattern.search(line)
    ]
    assert not found, found


@pytest.mark.slow
def test_over_a_dem_the_grounds_warnings_replace_the_layouts(hill_plans):
    """The hill plans: at most one warning of each kind, the ground's (its words say so)."""
    for plan in hill_plans.values():
        for kind in Kind:
            mine = [w for w in plan.warnings if getattr(w, "kind", None) is kind]
            assert len(mine) <= 1, (kind, mine)
            if mine and kind is Kind.PROMISE_SHORT:
                assert "on the real ground" in mine[0]
            if mine and kind is Kind.HIGH_ABOVE:  # the strip plan's: the ground's, not the layout's
                assert "the lowest ground its photos see" in mine[0]
    assert any(getattr(w, "kind", None) is Kind.HIGH_ABOVE for w in hill_plans["strip"].warnings)
