"""Measures of mu(t) on series drawn by hand: the first prominent maximum before full detachment."""

from __future__ import annotations

import numpy as np
import pytest

from springblock.observe.friction_curve import first_prominent_peak

# A rise to 0.8, a dip to 0.7, a second, higher peak 0.9, then the drop: the largest value is 0.9,
# the first prominent maximum 0.8 (prominence 0.1, an eighth of the peak).
MU = np.concatenate([np.linspace(0, 0.8, 41), np.linspace(0.8, 0.7, 11)[1:], np.linspace(0.7, 0.9, 21)[1:]])
MU = np.concatenate([MU, np.linspace(0.9, 0.5, 21)[1:]])


def test_the_first_prominent_maximum_is_the_early_peak():
    assert first_prominent_peak(MU, 1e-7, 90e-7) == pytest.approx(0.8)
    # more prominence asked for than the early peak has: the largest value
    assert first_prominent_peak(MU, 1e-7, 90e-7, prominence=0.2) == pytest.approx(0.9)


def test_only_the_samples_before_full_detachment_count():
    # up to the bottom of the dip the early peak is the largest and only maximum
    assert first_prominent_peak(MU, 1e-7, 50e-7) == pytest.approx(0.8)
    assert first_prominent_peak(np.linspace(0, 1, 11), 1e-7, 10e-7) == pytest.approx(
        1.0
    )  # no maximum: the top


def test_small_wiggles_are_not_peaks():
    wiggly = MU + 1e-4 * np.sin(np.arange(MU.size) * 2.0)
    assert first_prominent_peak(wiggly, 1e-7, 90e-7) == pytest.approx(0.8, abs=2e-4)


def test_undefined_without_full_detachment_or_samples():
    assert first_prominent_peak(MU, 1e-7, None) is None
    assert first_prominent_peak(np.array([]), 1e-7, 1e-6) is None
