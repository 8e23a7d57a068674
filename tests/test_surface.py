"""Tests of the pattern library (springblock.surface) and of the ``surface show`` command."""

from __future__ import annotations

import argparse
import re

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from springblock import surface
from springblock.cli import surface as surface_cli
from springblock.errors import ConfigError
from springblock.model.params import Parameters


def drawn(*rows: str) -> np.ndarray:
    """A mask drawn by hand: text row k is i = k (x), character j is j (y); '#' = contact."""
    return np.array([[c == "#" for c in row] for row in rows], dtype=bool)


# ----- each pattern against a hand-drawn 8 x 8 mask --------------------------------------------

TRANSVERSAL_2 = drawn(
    "########",
    "########",
    "........",
    "........",
    "########",
    "########",
    "........",
    "........",
)
LONGITUDINAL_2 = drawn(*["##..##.."] * 8)
CAVITIES_2 = drawn(
    "########",
    "########",
    "##..##..",
    "##..##..",
    "########",
    "########",
    "##..##..",
    "##..##..",
)
PILLARS_2 = drawn(
    "##..##..",
    "##..##..",
    "........",
    "........",
    "##..##..",
    "##..##..",
    "........",
    "........",
)
# s2_2_1: segments of n_d = 2 along j; on j = 2, 3, 6, 7 the stripes are shifted by n_in = 1 along x.
TREAD_2_2_1 = drawn(
    "##..##..",
    "########",
    "..##..##",
    "........",
    "##..##..",
    "########",
    "..##..##",
    "........",
)
# n_px = 3, n_py = 1, n_gx = 1, n_gy = 2: pillars at i mod 4 < 3, j mod 3 < 1.
RECT_3_1_1_2 = drawn(
    "#..#..#.",
    "#..#..#.",
    "#..#..#.",
    "........",
    "#..#..#.",
    "#..#..#.",
    "#..#..#.",
    "........",
)


@pytest.mark.parametrize(
    "spec, expected, fraction",
    [
        ("smooth", drawn(*["########"] * 8), 1.0),
        ({"pattern": "transversal_grooves", "n": 2}, TRANSVERSAL_2, 0.5),
        ({"pattern": "longitudinal_grooves", "n": 2}, LONGITUDINAL_2, 0.5),
        ({"pattern": "square_cavities", "n": 2}, CAVITIES_2, 0.75),
        ({"pattern": "square_pillars", "n": 2}, PILLARS_2, 0.25),
        ({"pattern": "tread", "n_g": 2, "n_d": 2, "n_in": 1}, TREAD_2_2_1, 0.5),
        ("s2_2_1", TREAD_2_2_1, 0.5),
        (
            {"pattern": "rectangular_pillars", "n_px": 3, "n_py": 1, "n_gx": 1, "n_gy": 2},
            RECT_3_1_1_2,
            18 / 64,
        ),
    ],
)
def test_pattern_matches_drawing(spec, expected, fraction):
    mask = surface.from_spec(spec, 8, 8)
    assert mask.dtype == bool and mask.shape == (8, 8) and mask.flags.c_contiguous
    np.testing.assert_array_equal(mask, expected)
    assert surface.contact_fraction(mask) == pytest.approx(fraction)


def test_n_g_and_n_p_apart():
    # Stripes of contact n_p = 3, grooves n_g = 1: period 4.
    np.testing.assert_array_equal(
        surface.from_spec({"pattern": "transversal_grooves", "n_g": 1, "n_p": 3}, 8, 3),
        drawn("###", "###", "###", "...", "###", "###", "###", "..."),
    )
    # Cavities of n_g = 1 separated by walls n_p = 3: detached at i, j in {3, 7}.
    cav = surface.from_spec({"pattern": "square_cavities", "n_g": 1, "n_p": 3}, 8, 8)
    assert sorted(zip(*np.nonzero(~cav))) == [(3, 3), (3, 7), (7, 3), (7, 7)]
    # Pillars n_p = 1 spaced by n_g = 3: contact at i, j in {0, 4}.
    pil = surface.from_spec({"pattern": "square_pillars", "n_g": 3, "n_p": 1}, 8, 8)
    assert sorted(zip(*np.nonzero(pil))) == [(0, 0), (0, 4), (4, 0), (4, 4)]
    # Only one of n_g, n_p: the other equals it (the paper's convention).
    np.testing.assert_array_equal(surface.from_spec({"pattern": "square_pillars", "n_g": 2}, 8, 8), PILLARS_2)
    np.testing.assert_array_equal(surface.from_spec({"pattern": "square_pillars", "n_p": 2}, 8, 8), PILLARS_2)


def test_direct_builders_agree_with_from_spec():
    np.testing.assert_array_equal(surface.transversal_grooves(8, 8, 2), TRANSVERSAL_2)
    np.testing.assert_array_equal(surface.longitudinal_grooves(8, 8, 2), LONGITUDINAL_2)
    np.testing.assert_array_equal(surface.square_cavities(8, 8, 2), CAVITIES_2)
    np.testing.assert_array_equal(surface.square_pillars(8, 8, 2), PILLARS_2)
    np.testing.assert_array_equal(surface.tread(8, 8, 2, 2, 1), TREAD_2_2_1)
    np.testing.assert_array_equal(surface.rectangular_pillars(8, 8, 3, 1, 1, 2), RECT_3_1_1_2)


def test_paper_definitions_n_g_equal_n_p():
    # The paper's definitions with n_g = n_p = n, written with integer division, at its N = 120.
    i, j = np.meshgrid(np.arange(120), np.arange(120), indexing="ij")
    for n in (1, 2, 3, 4, 6, 10, 20, 30):
        np.testing.assert_array_equal(
            surface.from_spec(f"transversal_grooves:n={n}", 120, 120), (i // n) % 2 == 0
        )
        np.testing.assert_array_equal(
            surface.from_spec(f"longitudinal_grooves:n={n}", 120, 120), (j // n) % 2 == 0
        )
        np.testing.assert_array_equal(
            surface.from_spec(f"square_cavities:n={n}", 120, 120),
            ~(((i // n) % 2 == 1) & ((j // n) % 2 == 1)),
        )
        np.testing.assert_array_equal(
            surface.from_spec(f"square_pillars:n={n}", 120, 120), ((i // n) % 2 == 0) & ((j // n) % 2 == 0)
        )


def test_table_7_treads_have_half_contact_and_meander():
    for name in surface.TABLE_7:
        c = surface.canonical(name)
        mask = surface.from_spec(name, 120, 120)
        assert surface.contact_fraction(mask) == 0.5, name
        # every column j is a stripe pattern shifted by 0 or n_in
        n, d, s = c["n_g"], c["n_d"], c["n_in"]
        grooves = surface.transversal_grooves(120, 120, n)
        for j in (0, d - 1, d, 2 * d, 3 * d - 1):
            shift = s if (j // d) % 2 else 0
            np.testing.assert_array_equal(mask[:, j], np.roll(grooves[:, 0], shift))


def test_tread_readings_by_hand():
    # s3_4_2 on 12 x 12 (period 6): the ratchet shifts rows 0..3 of each segment by
    # (j mod 4) * 2 // 3 = 0, 0, 1, 2 (one inclined edge, then straight back), both edges together
    grooves = surface.transversal_grooves(12, 12, 3)[:, 0]
    spec = {"pattern": "tread", "n_g": 3, "n_d": 4, "n_in": 2}
    ratchet = surface.from_spec({**spec, "reading": "ratchet"}, 12, 12)
    for j, shift in enumerate([0, 0, 1, 2] * 3):
        np.testing.assert_array_equal(ratchet[:, j], np.roll(grooves, shift))
    assert surface.contact_fraction(ratchet) == 0.5
    # the meander moves by n_in / L = 1 per row over the first L = min(4, 2) = 2 rows of each
    # segment: shifts 1, 0, 0, 0 | 1, 2, 2, 2 | 1, 0, 0, 0 (the first segment comes down from 2)
    meander = surface.from_spec({**spec, "reading": "meander"}, 12, 12)
    for j, shift in enumerate([1, 0, 0, 0, 1, 2, 2, 2, 1, 0, 0, 0]):
        np.testing.assert_array_equal(meander[:, j], np.roll(grooves, shift))
    assert surface.contact_fraction(meander) == 0.5


def test_a_meander_keeps_pawls_and_grooves_connected():
    # n_in = n_p: the staggered pawls break into rectangles; the meander's inclined strokes keep
    # each pawl one strip
    from springblock.observe.fronts import clusters

    spec = {"pattern": "tread", "n_g": 3, "n_d": 4, "n_in": 3}
    staggered = surface.from_spec(spec, 12, 16)
    meander = surface.from_spec({**spec, "reading": "meander"}, 12, 16)
    assert clusters(staggered).max() > 2
    assert clusters(meander).max() == 2  # one strip per period along x


def test_the_default_reading_keeps_the_tread_and_its_key():
    assert "reading" not in surface.canonical(
        {"pattern": "tread", "n_g": 6, "n_d": 10, "n_in": 4, "reading": "staggered"}
    )
    np.testing.assert_array_equal(
        surface.from_spec("s6_10_4", 60, 60),
        surface.from_spec(
            {"pattern": "tread", "n_g": 6, "n_d": 10, "n_in": 4, "reading": "staggered"}, 60, 60
        ),
    )
    assert "ratchet" in surface.describe(
        {"pattern": "tread", "n_g": 6, "n_d": 10, "n_in": 4, "reading": "ratchet"}
    )
    with pytest.raises(ConfigError, match="surface.reading"):
        surface.canonical({"pattern": "tread", "n_g": 6, "n_d": 10, "n_in": 4, "reading": "zigzag"})
    with pytest.raises(ConfigError, match="surface.n_d"):
        surface.canonical({"pattern": "tread", "n_g": 6, "n_d": 1, "n_in": 4, "reading": "ratchet"})


def test_table_8_rectangular_pillars():
    for name, (px, py, gx, gy) in surface.TABLE_8.items():
        spec = f"rectangular_pillars:{px},{py},{gx},{gy}"
        mask = surface.from_spec(spec, 144, 144)  # 144: a whole number of periods for every set
        assert surface.contact_fraction(mask) == pytest.approx(px * py / ((px + gx) * (py + gy))), name
        # first pillar covers i < n_px, j < n_py, then a gap
        assert mask[:px, :py].all() and not mask[px : px + gx, :].any() and not mask[:, py : py + gy].any()


def test_longitudinal_is_transversal_transposed():
    for n in (1, 2, 3, 5, 7):
        t = surface.from_spec({"pattern": "transversal_grooves", "n_g": n, "n_p": n + 1}, 30, 30)
        lo = surface.from_spec({"pattern": "longitudinal_grooves", "n_g": n, "n_p": n + 1}, 30, 30)
        np.testing.assert_array_equal(lo, t.T)
    # non-square mesh: longitudinal(nx, ny) = transversal(ny, nx).T
    np.testing.assert_array_equal(
        surface.longitudinal_grooves(10, 24, 3), surface.transversal_grooves(24, 10, 3).T
    )


def test_pillars_and_cavities_transposition_symmetric():
    for name in ("square_pillars", "square_cavities"):
        m = surface.from_spec(f"{name}:n=3", 24, 24)
        np.testing.assert_array_equal(m, m.T)


def test_load_sharing_pillars_twice_grooves():
    p = Parameters(nx=120, ny=120)
    for n in (2, 4, 10):
        grooves = surface.from_spec(f"transversal_grooves:n={n}", 120, 120)
        pillars = surface.from_spec(f"square_pillars:n={n}", 120, 120)
        f_grooves = p.F_n(int(grooves.sum()))
        f_pillars = p.F_n(int(pillars.sum()))
        assert f_pillars == pytest.approx(2 * f_grooves)
        assert f_grooves == pytest.approx(2 * p.F_n(120 * 120))
        # total load is the same for every pattern
        assert f_pillars * pillars.sum() == pytest.approx(p.F_N)


# ----- masks from arrays and files --------------------------------------------------------------


def test_mask_from_array_and_npy(tmp_path):
    m = TREAD_2_2_1
    np.testing.assert_array_equal(surface.from_spec(m, 8, 8), m)
    np.testing.assert_array_equal(
        surface.from_spec({"pattern": "mask", "array": m.astype(int).tolist()}, 8, 8), m
    )
    np.testing.assert_array_equal(
        surface.from_spec({"pattern": "mask", "array": m, "invert": True}, 8, 8), ~m
    )
    f = tmp_path / "m.npy"
    np.save(f, m)
    np.testing.assert_array_equal(surface.from_spec({"pattern": "mask", "file": str(f)}, 8, 8), m)
    np.testing.assert_array_equal(surface.from_spec(f"mask:file={f}", 8, 8), m)
    np.testing.assert_array_equal(surface.from_spec(str(f), 8, 8), m)
    # relative file names are taken relative to base_dir (the config's directory)
    np.testing.assert_array_equal(
        surface.from_spec({"pattern": "mask", "file": "m.npy"}, 8, 8, base_dir=tmp_path), m
    )


@pytest.mark.parametrize("suffix", [".png", ".bmp", ".tif", ".npy"])
def test_write_mask_round_trip(tmp_path, suffix):
    rng = np.random.default_rng(3)
    m = rng.random((7, 5)) < 0.4
    m[0, 0] = True
    path = surface.write_mask(m, tmp_path / f"m{suffix}")
    np.testing.assert_array_equal(surface.from_spec({"pattern": "mask", "file": str(path)}, 7, 5), m)


def test_image_orientation_and_threshold(tmp_path):
    from PIL import Image

    # 4 columns (nx = 4) x 3 rows (ny = 3); row 0 is the top, j = ny - 1 = 2.
    grey = np.full((3, 4), 255, dtype=np.uint8)
    grey[0, 0] = 0  # top left: i = 0, j = 2
    grey[2, 3] = 100  # bottom right: i = 3, j = 0, grey level 0.39
    f = tmp_path / "pic.png"
    Image.fromarray(grey, mode="L").save(f)
    m = surface.from_spec({"pattern": "mask", "file": str(f)}, 4, 3)
    expected = np.zeros((4, 3), dtype=bool)
    expected[0, 2] = expected[3, 0] = True
    np.testing.assert_array_equal(m, expected)
    # a lower threshold keeps only the black pixel; invert swaps
    m = surface.from_spec(f"mask:file={f},threshold=0.3", 4, 3)
    assert m.sum() == 1 and m[0, 2]
    m = surface.from_spec({"pattern": "mask", "file": str(f), "threshold": 0.3, "invert": True}, 4, 3)
    assert m.sum() == 11 and not m[0, 2]
    # colour with transparency: transparent counts as white
    rgba = np.zeros((3, 4, 4), dtype=np.uint8)
    rgba[0, 0] = (0, 0, 0, 255)
    f2 = tmp_path / "pic_rgba.png"
    Image.fromarray(rgba, mode="RGBA").save(f2)
    m = surface.from_spec({"pattern": "mask", "file": str(f2)}, 4, 3)
    assert m.sum() == 1 and m[0, 2]


def test_image_written_by_matplotlib_round_trip(tmp_path):
    import matplotlib.image

    m = PILLARS_2[:, :6]  # 8 x 6
    f = tmp_path / "mpl.png"
    matplotlib.image.imsave(f, np.where(m.T[::-1], 0.0, 1.0), cmap="gray", vmin=0, vmax=1)
    np.testing.assert_array_equal(surface.from_spec(f"mask:file={f}", 8, 6), m)


# ----- parse_spec, canonical, describe ----------------------------------------------------------


@pytest.mark.parametrize(
    "text, expected",
    [
        ("smooth", {"pattern": "smooth"}),
        ("  Smooth ", {"pattern": "smooth"}),
        ("transversal_grooves:n=4", {"pattern": "transversal_grooves", "n": 4}),
        ("transversal-grooves:4", {"pattern": "transversal_grooves", "n": 4}),
        ("square_pillars:n_g=4,n_p=2", {"pattern": "square_pillars", "n_g": 4, "n_p": 2}),
        ("square_cavities:4,2", {"pattern": "square_cavities", "n_g": 4, "n_p": 2}),
        ("s6_10_4", {"pattern": "s6_10_4"}),
        ("tread:20,4,10", {"pattern": "tread", "n_g": 20, "n_d": 4, "n_in": 10}),
        (
            "rectangular_pillars:8,2,4,4",
            {"pattern": "rectangular_pillars", "n_px": 8, "n_py": 2, "n_gx": 4, "n_gy": 4},
        ),
        (
            "rectangular_pillars:8,2,n_gy=6,n_gx=4",
            {"pattern": "rectangular_pillars", "n_px": 8, "n_py": 2, "n_gx": 4, "n_gy": 6},
        ),
        ("mask:file=m.png,threshold=0.4", {"pattern": "mask", "file": "m.png", "threshold": 0.4}),
        ("mask:file=m.png,invert=true", {"pattern": "mask", "file": "m.png", "invert": True}),
        ("mask:dir/m.npy", {"pattern": "mask", "file": "dir/m.npy"}),
        ("dir/m.png", {"pattern": "mask", "file": "dir/m.png"}),
        ("C:\\masks\\m.png", {"pattern": "mask", "file": "C:\\masks\\m.png"}),
    ],
)
def test_parse_spec(text, expected):
    assert surface.parse_spec(text) == expected


@pytest.mark.parametrize(
    "spec, text",
    [
        (None, "smooth"),
        ({}, "smooth"),
        ("square_pillars:n=4", "square pillars n_g=4 n_p=4"),
        ({"pattern": "transversal_grooves", "n_g": 4, "n_p": 2}, "transversal grooves n_g=4 n_p=2"),
        ("s6_10_4", "tread s6_10_4 (n_g=6 n_d=10 n_in=4)"),
        ({"pattern": "tread", "n_g": 20, "n_d": 4, "n_in": 10}, "tread s20_4_10 (n_g=20 n_d=4 n_in=10)"),
        ("rectangular_pillars:8,2,4,4", "rectangular pillars n_px=8 n_py=2 n_gx=4 n_gy=4"),
        ("mask:file=m.png", "mask m.png threshold=0.5"),
        ("mask:file=m.npy,invert=true", "mask m.npy inverted"),
        (np.ones((2, 2), bool), "mask (array)"),
    ],
)
def test_describe(spec, text):
    assert surface.describe(spec) == text


def test_canonical():
    assert surface.canonical("s6_10_4") == {"pattern": "tread", "n_g": 6, "n_p": 6, "n_d": 10, "n_in": 4}
    assert surface.canonical({"pattern": "square_pillars", "n": 4}) == {
        "pattern": "square_pillars",
        "n_g": 4,
        "n_p": 4,
    }
    # the canonical form builds the same mask
    for spec in ("s6_10_4", "square_cavities:n_g=3,n_p=5", "rectangular_pillars:8,2,4,6"):
        np.testing.assert_array_equal(
            surface.from_spec(surface.canonical(spec), 60, 48), surface.from_spec(spec, 60, 48)
        )


# ----- bad inputs ------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "spec, key, words",
    [
        ("transverse_grooves:n=4", "surface.pattern", "did you mean 'transversal_grooves'"),
        ({"pattern": "pillars", "n": 2}, "surface.pattern", "allowed"),
        ("s6_10", "surface.pattern", "s<n_g>_<n_d>_<n_in>"),
        ({"pattern": 3}, "surface.pattern", "allowed"),
        ("", "surface", "empty"),
        ({"pattern": "square_pillars"}, "surface.n", "needs a size"),
        ({"pattern": "square_pillars", "n": 0}, "surface.n", "[1, "),
        ({"pattern": "square_pillars", "n": -2}, "surface.n", "[1, "),
        ({"pattern": "square_pillars", "n": 2.5}, "surface.n", "integer"),
        ({"pattern": "square_pillars", "n": True}, "surface.n", "integer"),
        ({"pattern": "square_pillars", "n": "four"}, "surface.n", "integer"),
        ({"pattern": "square_pillars", "n_g": 2, "n_p": 0}, "surface.n_p", "[1, "),
        ({"pattern": "square_pillars", "n": 2, "n_g": 2}, "surface.n", "not both"),
        ({"pattern": "square_pillars", "n": 2, "ng": 2}, "surface.ng", "did you mean 'n_g'"),
        ({"pattern": "smooth", "n": 2}, "surface.n", "no keys"),
        ({"pattern": "transversal_grooves", "n": 16}, "surface.n", "1 <= n <= 15"),
        ({"pattern": "transversal_grooves", "n_g": 2, "n_p": 16}, "surface.n_p", "no groove"),
        ({"pattern": "longitudinal_grooves", "n": 12}, "surface.n", "ny = 12"),
        ({"pattern": "square_cavities", "n": 12}, "surface.n", "no cavity"),
        ({"pattern": "square_pillars", "n": 16}, "surface.n", "no gap"),
        ({"pattern": "tread", "n_g": 2, "n_d": 2}, "surface.n_in", "n_in"),
        ({"pattern": "tread", "n_g": 2, "n_d": 2, "n_in": 4}, "surface.n_in", "[1, 3]"),
        ({"pattern": "tread", "n_g": 2, "n_d": 12, "n_in": 1}, "surface.n_d", "plain grooves"),
        ("s6_10_4:2", "surface", "no values"),
        ({"pattern": "s6_10_4", "n_in": 2}, "surface.n_in", "no other key"),
        ({"pattern": "rectangular_pillars", "n_px": 8, "n_py": 2, "n_gx": 4}, "surface.n_gy", "needs"),
        (
            {"pattern": "rectangular_pillars", "n_px": 16, "n_py": 12, "n_gx": 4, "n_gy": 4},
            "surface.n_px",
            "whole",
        ),
        ("rectangular_pillars:8,2,4,4,1", "surface", "at most 4"),
        ("square_pillars:n=2,n=3", "surface.n", "twice"),
        ("square_pillars:n=2,", "surface", "empty value"),
        ({"pattern": "mask"}, "surface.file", "exactly one"),
        ({"pattern": "mask", "array": np.zeros((16, 12), bool)}, "surface.array", "no contact"),
        (
            {"pattern": "mask", "array": np.ones((16, 12), bool), "invert": True},
            "surface.array",
            "no contact",
        ),
        ({"pattern": "mask", "array": np.ones((12, 16), bool)}, "surface.array", "(16, 12)"),
        ({"pattern": "mask", "array": np.full((16, 12), 0.5)}, "surface.array", "0/1"),
        ({"pattern": "mask", "array": [[1, 0], [1]]}, "surface.array", "rectangular"),
        (
            {"pattern": "mask", "array": np.ones((16, 12), bool), "threshold": 0.5},
            "surface.threshold",
            "image",
        ),
        ({"pattern": "mask", "file": "x.png", "threshold": 1.5}, "surface.threshold", "[0, 1]"),
        ({"pattern": "mask", "file": "x.png", "threshold": float("nan")}, "surface.threshold", "[0, 1]"),
        ({"pattern": "mask", "file": "x.png", "invert": "maybe"}, "surface.invert", "true or false"),
        (
            {"pattern": "mask", "file": "x.png", "thresold": 0.5},
            "surface.thresold",
            "did you mean 'threshold'",
        ),
        (42, "surface", "expected"),
    ],
)
def test_bad_specs(spec, key, words):
    with pytest.raises(ConfigError) as err:
        surface.from_spec(spec, 16, 12)
    assert err.value.key == key
    assert words in str(err.value)


def test_bad_files(tmp_path):
    from PIL import Image

    def error(spec):
        with pytest.raises(ConfigError) as err:
            surface.from_spec(spec, 8, 6)
        assert err.value.key.startswith("surface.")
        return str(err.value)

    missing = tmp_path / "missing.png"
    assert "not found" in error(f"mask:file={missing}") and str(missing) in error(str(missing))
    assert "not found" in error(str(tmp_path / "missing.npy"))
    junk = tmp_path / "junk.png"
    junk.write_text("not an image")
    assert "not a readable image" in error(str(junk))
    junk_npy = tmp_path / "junk.npy"
    junk_npy.write_text("not an array")
    assert "not a readable .npy" in error(str(junk_npy))
    wrong = tmp_path / "wrong.png"
    Image.fromarray(np.zeros((6, 9), np.uint8), mode="L").save(wrong)  # 9 x 6 pixels
    msg = error(str(wrong))
    assert str(wrong) in msg and "9 x 6" in msg and "8 x 6" in msg
    wrong_npy = tmp_path / "wrong.npy"
    np.save(wrong_npy, np.ones((6, 8), bool))
    msg = error(str(wrong_npy))
    assert str(wrong_npy) in msg and "(6, 8)" in msg and "(8, 6)" in msg
    white = tmp_path / "white.png"
    Image.fromarray(np.full((6, 8), 255, np.uint8), mode="L").save(white)
    assert "no contact block" in error(str(white))
    with pytest.raises(ConfigError) as err:
        surface.from_spec({"pattern": "mask", "file": str(white), "threshold": 0.0}, 8, 6)
    assert err.value.key == "surface.threshold"
    np_file = tmp_path / "ok.npy"
    np.save(np_file, np.ones((8, 6), bool))
    with pytest.raises(ConfigError) as err:
        surface.from_spec({"pattern": "mask", "file": str(np_file), "threshold": 0.5}, 8, 6)
    assert err.value.key == "surface.threshold"
    with pytest.raises(ConfigError) as err:
        surface.write_mask(np.ones((3, 3), bool), tmp_path / "m.jpg")
    assert "unsupported" in str(err.value)


def test_existing_api_unchanged():
    assert surface.smooth(3, 2).all() and surface.smooth(3, 2).shape == (3, 2)
    np.testing.assert_array_equal(surface.check_mask(None, 3, 2), np.ones((3, 2), bool))
    np.testing.assert_array_equal(
        surface.check_mask([[1, 0], [0, 0], [0, 1]], 3, 2), np.array([[1, 0], [0, 0], [0, 1]], bool)
    )
    with pytest.raises(ConfigError):
        surface.check_mask(np.zeros((3, 2), bool), 3, 2)
    for spec in (None, {}, "smooth", {"pattern": "smooth"}):
        assert surface.from_spec(spec, 4, 5).all()
    assert surface.contact_fraction(PILLARS_2) == 0.25


# ----- the pattern registry ----------------------------------------------------------------------

CHECKERBOARD_2 = drawn(
    "##..##",
    "##..##",
    "..##..",
    "..##..",
    "##..##",
    "##..##",
)


@pytest.fixture
def checkerboard():
    """A pattern registered for one test only: squares ``side`` x ``side``, contact on alternate ones."""

    @surface.register(
        "checkerboard",
        keys={"side": "side of the squares (blocks)"},
        positional=("side",),
        description="side x side squares, contact on alternate ones",
        examples=("checkerboard:2",),
    )
    def build(nx, ny, side):
        i, j = np.indices((nx, ny))
        return (i // side + j // side) % 2 == 0

    yield build
    surface.unregister("checkerboard")


def test_registered_pattern_works_everywhere(checkerboard, tmp_path, capsys):
    from springblock.model import config as cfg

    assert surface.parse_spec("checkerboard:2") == {"pattern": "checkerboard", "side": 2}
    assert surface.parse_spec("checkerboard:side=2") == {"pattern": "checkerboard", "side": 2}
    assert surface.canonical("checkerboard:2") == {"pattern": "checkerboard", "side": 2}
    assert surface.describe({"pattern": "checkerboard", "side": "2"}) == "checkerboard side=2"
    for spec in ("checkerboard:2", {"pattern": "checkerboard", "side": 2}):
        np.testing.assert_array_equal(surface.from_spec(spec, 6, 6), CHECKERBOARD_2)
    assert "side" in surface.spec_keys()
    assert "checkerboard" in surface.pattern_list()
    rc = cfg.resolve({"mesh": {"n": 6}, "surface": {"pattern": "checkerboard", "side": 2}})
    np.testing.assert_array_equal(rc.contact(), CHECKERBOARD_2)
    # the generic checks know its keys
    for spec, key, words in [
        (
            {"pattern": "checkerboard"},
            "surface.side",
            "pattern 'checkerboard' needs side (an integer in [1, ",
        ),
        ("checkerboard:0", "surface.side", "[1, "),
        ("checkerboard:sid=2", "surface.sid", "did you mean 'side'"),
        ("checkerboard:2,3", "surface", "at most 1 bare values (side)"),
        ("checkerbord:2", "surface.pattern", "did you mean 'checkerboard'"),
    ]:
        with pytest.raises(ConfigError) as err:
            surface.from_spec(spec, 6, 6)
        assert err.value.key == key and words in str(err.value), spec
    # the listing of surface show --help, and the command itself
    listing = surface_cli.patterns_help()
    assert "checkerboard:side" in listing and "side x side squares" in listing
    assert "checkerboard:2" in listing
    assert _cli(["surface", "show", "checkerboard:2", "--n", "8", "--out", str(tmp_path / "c.png")]) == 0
    assert "checkerboard side=2 on 8 x 8 blocks: contact fraction 0.500000" in capsys.readouterr().out


def test_unregistered_pattern_is_unknown():
    surface.register("rows", keys={}, positional=(), description="every other row in contact")(
        lambda nx, ny: np.arange(nx)[:, None] % 2 == np.zeros(ny, int)[None, :]
    )
    try:
        assert surface.describe("rows") == "rows" and surface.from_spec("rows", 4, 3)[::2].all()
        assert "every other row" in surface_cli.patterns_help()
    finally:
        assert surface.unregister("rows").name == "rows"
    with pytest.raises(ConfigError) as err:
        surface.from_spec("rows", 4, 3)
    assert err.value.key == "surface.pattern" and "every other row" not in surface_cli.patterns_help()
    with pytest.raises(KeyError):
        surface.unregister("rows")


def test_registry_refuses_duplicates_and_inconsistent_patterns(checkerboard):
    names = [p.name for p in surface.registered()]

    def build(nx, ny):
        return np.ones((nx, ny), bool)

    for name, fields, words in [
        ("checkerboard", {}, "registered already"),
        ("smooth", {}, "registered already"),
        ("s1_2_3", {}, "is a name of 'tread'"),
        ("Zigzag", {}, "lowercase"),
        ("zigzag", {"positional": ("n",)}, "unknown keys ['n']"),
        ("zigzag", {"keys": {"n": ""}, "alone": "m"}, "unknown keys ['m']"),
        ("zigzag", {"keys": {"n": ""}, "name_form": "z<n>_<m>"}, "unknown keys ['m']"),
        ("zigzag", {"keys": {"n": ""}, "name_form": "<n>"}, "literal prefix"),
    ]:
        with pytest.raises(ValueError, match=re.escape(words)):
            surface.register(name, **{"keys": {}, "positional": (), "description": "", **fields})(build)
    surface.register("p1", keys={}, positional=(), description="")(build)
    try:
        with pytest.raises(ValueError, match="takes the name 'p1'"):
            surface.register("zigzag", keys={"n": ""}, positional=(), description="", name_form="p<n>")(build)
    finally:
        surface.unregister("p1")
    assert [p.name for p in surface.registered()] == names


def test_builtin_registrations():
    from springblock.surface import registry

    assert tuple(p.name for p in surface.registered()) == surface.PATTERNS
    assert registry.get("tread").build is surface.tread and registry.get("smooth").build is surface.smooth
    # what each builder takes besides its values
    assert registry.get("square_pillars").context == ("given_as",)
    assert registry.get("mask").context == ("base_dir",)
    assert registry.get("rectangular_pillars").context == ()
    assert registry.get("tread").values_in_name("s6_10_4") == {"n_g": 6, "n_d": 10, "n_in": 4}
    assert registry.get("tread").values_in_name("s6_10") is None
    assert registry.get("tread").near_name_form("s6_10") and not registry.get("tread").near_name_form("sx")
    # every example of every pattern is a valid spec
    for p in surface.registered():
        assert p.examples, p.name
        for example in p.examples:
            assert surface.canonical(example)["pattern"] == p.name, example


# ----- properties ------------------------------------------------------------------------------


@settings(max_examples=150, deadline=None)
@given(N=st.integers(2, 150), data=st.data())
def test_grooves_fraction_property(N, data):
    n = data.draw(st.integers(1, N - 1), label="n")
    t = surface.from_spec({"pattern": "transversal_grooves", "n": n}, N, N)
    lo = surface.from_spec({"pattern": "longitudinal_grooves", "n": n}, N, N)
    for m in (t, lo):
        assert m.shape == (N, N) and m.dtype == bool and m.any() and not m.all()
        # an incomplete last period shifts the fraction by at most n / (2 N)
        assert abs(surface.contact_fraction(m) - 0.5) <= n / (2 * N) + 1e-12
    if N % (2 * n) == 0:
        assert surface.contact_fraction(t) == 0.5
    np.testing.assert_array_equal(lo, t.T)


@settings(max_examples=100, deadline=None)
@given(nx=st.integers(2, 80), ny=st.integers(2, 80), data=st.data())
def test_tread_and_pillars_property(nx, ny, data):
    n = data.draw(st.integers(1, nx - 1), label="n")
    d = data.draw(st.integers(1, ny - 1), label="n_d")
    s = data.draw(st.integers(1, 2 * n - 1), label="n_in")
    m = surface.from_spec({"pattern": "tread", "n_g": n, "n_d": d, "n_in": s}, nx, ny)
    assert m.shape == (nx, ny) and m.any() and not m.all()
    assert abs(surface.contact_fraction(m) - 0.5) <= n / (2 * nx) + 1e-12
    if nx % (2 * n) == 0:
        assert surface.contact_fraction(m) == 0.5
    k = data.draw(st.integers(1, max(nx, ny) - 1), label="k")
    for name in ("square_pillars", "square_cavities"):
        if name == "square_cavities" and k >= min(nx, ny):
            continue
        p = surface.from_spec({"pattern": name, "n": k}, nx, ny)
        assert p.shape == (nx, ny) and p[0, 0] and not p.all()


# ----- the surface command ---------------------------------------------------------------------


def _cli(argv):
    parser = argparse.ArgumentParser(prog="springblock")
    sub = parser.add_subparsers(dest="command", required=True)
    surface_cli.add_parser(sub)
    args = parser.parse_args(argv)
    return args.func(args)


def test_cli_show(tmp_path, capsys):
    out = tmp_path / "p.png"
    export = tmp_path / "mask.png"
    assert (
        _cli(
            ["surface", "show", "square_pillars:n=4", "--n", "24", "--out", str(out), "--export", str(export)]
        )
        == 0
    )
    text = capsys.readouterr().out
    assert "square pillars n_g=4 n_p=4" in text and "0.250000" in text and str(out) in text
    assert out.stat().st_size > 0
    from PIL import Image

    with Image.open(out) as img:
        assert img.format == "PNG"
    np.testing.assert_array_equal(
        surface.from_spec(f"mask:file={export}", 24, 24), surface.from_spec("square_pillars:n=4", 24, 24)
    )


def test_cli_show_default_name_and_mesh(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert _cli(["surface", "show", "s6_10_4", "--nx", "48", "--ny", "30"]) == 0
    text = capsys.readouterr().out
    assert "48 x 30" in text and "0.500000" in text
    assert (tmp_path / "surface_tread_s6_10_4.png").exists()


def test_cli_show_toml(tmp_path, capsys):
    np.save(tmp_path / "m.npy", PILLARS_2)
    cfg = tmp_path / "run.toml"
    cfg.write_text('[mesh]\nn = 8\n[surface]\npattern = "mask"\nfile = "m.npy"\n')
    assert _cli(["surface", "show", str(cfg), "--out", str(tmp_path / "p.png")]) == 0
    assert "0.250000" in capsys.readouterr().out


@pytest.mark.parametrize(
    "argv, key",
    [
        (["surface", "show", "smooth", "--n", "10", "--nx", "5"], "--n"),
        (["surface", "show", "smooth", "--n", "0"], "--n"),
        (["surface", "show", "square_pillars:n=40", "--n", "20"], "surface.n"),
        (["surface", "show", "smooth", "--n", "4", "--out", "x.nosuchformat"], "--out"),
    ],
)
def test_cli_errors(argv, key, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(ConfigError) as err:
        _cli(argv)
    assert err.value.key == key
