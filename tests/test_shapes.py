"""The trapezoid asymmetry of the regions of a mask, on displacement fields drawn by hand."""

from __future__ import annotations

import numpy as np
import pytest

from springblock.observe.shapes import trapezoid_asymmetry

L = 1e-5  # block spacing [m]


def square_regions(n=20, size=4, period=10):
    """Squares of size x size blocks on a period, away from the mesh edge."""
    i = np.arange(n)
    on = (i % period >= 3) & (i % period < 3 + size)
    return on[:, None] & on[None, :]


def test_a_field_that_widens_forward_is_a_trapezoid_with_the_greater_base_forward():
    # u_y = alpha l (i - i0)(j - j0): the width of column i changes by alpha (i - i0) of itself,
    # so front - back = alpha (i_f - i_b) = alpha (size - 1), whatever the region's centre.
    region = square_regions()
    alpha = 1e-3
    ii, jj = np.meshgrid(np.arange(20), np.arange(20), indexing="ij")
    uy = alpha * L * (ii - 7.3) * (jj - 4.1)
    tz = trapezoid_asymmetry(uy, region, L)
    assert tz.n == 4
    assert tz.values == pytest.approx([alpha * 3] * 4, rel=1e-9)
    assert tz.mean == pytest.approx(alpha * 3, rel=1e-9) and tz.sd == pytest.approx(0.0, abs=1e-12)
    # the mirror image narrows forward
    assert trapezoid_asymmetry(-uy, region, L).mean == pytest.approx(-alpha * 3, rel=1e-9)


def test_a_uniform_stretch_or_a_shift_is_no_trapezoid():
    region = square_regions()
    jj = np.broadcast_to(np.arange(20)[None, :], (20, 20))
    stretch = trapezoid_asymmetry(2e-3 * L * jj, region, L)
    assert stretch.mean == pytest.approx(0.0, abs=1e-15)
    assert stretch.front_strain == pytest.approx(2e-3) and stretch.back_strain == pytest.approx(2e-3)
    assert trapezoid_asymmetry(np.full((20, 20), 3e-7), region, L).mean == 0.0


def test_regions_cut_by_the_mesh_edge_are_left_out():
    region = np.zeros((10, 10), bool)
    region[0:3, 2:5] = True  # touches i = 0
    region[5:8, 5:8] = True
    tz = trapezoid_asymmetry(np.zeros((10, 10)), region, L)
    assert tz.n == 1
    empty = trapezoid_asymmetry(np.zeros((10, 10)), np.zeros((10, 10), bool), L)
    assert empty.n == 0 and np.isnan(empty.mean)
