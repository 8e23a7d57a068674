"""Frozen reduced-size paper figures: figures 5a and 9 at size 'quick' give the committed
coefficients, run by run, and the committed verdicts, claim by claim (``paper.py``)."""

from __future__ import annotations

import pytest

from .paper import TARGETS, compute, load


@pytest.mark.slow  # about a minute on 2 cores
def test_reduced_figures_keep_their_numbers_and_verdicts(tmp_path):
    frozen = load()
    now = compute(tmp_path)
    assert sorted(now) == sorted(frozen) == sorted(TARGETS)
    for name in TARGETS:
        assert now[name]["runs"].keys() == frozen[name]["runs"].keys(), name
        moved = {
            k: (frozen[name]["runs"][k], v)
            for k, v in now[name]["runs"].items()
            if v != frozen[name]["runs"][k]
        }
        assert not moved, f"{name}: coefficients changed (frozen, now): {moved}"
        assert now[name]["verdicts"] == frozen[name]["verdicts"], name
