"""The summaries of the sample areas and the thesis's options table equal the recorded ones
(tests/data/summaries.json, written by tests/data/make_summaries.py): first recorded before
the planner's speed work, which changed no result, and again after the change to ground
metres, which changed areas and lengths by hundredths of a percent."""

import json
import math
from pathlib import Path

import pytest

from tests.data.make_summaries import CASES, summaries

RECORDED = json.loads((Path(__file__).parent / "data" / "summaries.json").read_text())


def same(a, b, path=""):
    if isinstance(a, dict):
        assert set(a) == set(b), path
        for k in a:
            same(a[k], b[k], f"{path}.{k}")
    elif isinstance(a, list):
        assert len(a) == len(b), path
        for i, (x, y) in enumerate(zip(a, b)):
            same(x, y, f"{path}[{i}]")
    elif isinstance(a, float) or isinstance(b, float):
        assert math.isclose(float(a), float(b), rel_tol=1e-9, abs_tol=1e-9), (path, a, b)
    else:
        assert a == b, (path, a, b)


@pytest.fixture(scope="module")
def now():
    return json.loads(json.dumps(summaries(), default=str))


@pytest.mark.parametrize("name", sorted(CASES) + ["options football_field 6D 24mm"])
def test_summary_unchanged(name, now):
    same(now[name], RECORDED[name], name)
