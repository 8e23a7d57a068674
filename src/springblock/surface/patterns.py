"""The built-in contact patterns: the paper's grooves, cavities, pillars and treads, and given masks.

Each builder returns the boolean mask (nx, ny) of its pattern and is registered with its keys,
positional form and description (:mod:`springblock.surface.registry`), in the order of the paper.
Sizes are in blocks (the paper's n = L / l); every periodic pattern starts with contact at
i = 0 (and j = 0), so a mask is never empty. Patterns are defined in the lattice frame: the
sliding direction is ``Parameters.sliding_angle``, and masks are never rotated.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from springblock.errors import ConfigError
from springblock.surface.masks import from_array, from_file
from springblock.surface.registry import Pattern, register, registered
from springblock.surface.values import MAX_SIZE, feature_size, feature_sizes, grey_threshold, mesh_size

# The paper's table 7: tread patterns (n_g = n_p, n_d, n_in).
TABLE_7 = (
    "s6_2_2",
    "s6_4_4",
    "s6_6_4",
    "s6_10_4",
    "s6_20_4",
    "s20_4_4",
    "s20_10_4",
    "s20_4_10",
    "s20_10_10",
    "s20_4_16",
    "s20_10_16",
)

# The paper's table 8: rectangular pillars (n_px, n_py, n_gx, n_gy), long side along x.
TABLE_8 = {"s1": (8, 2, 4, 4), "s2": (12, 3, 6, 6), "s3": (16, 4, 8, 8), "s4": (8, 2, 4, 6)}

# The keys of the patterns made of stripes of contact n_p wide and grooves n_g wide.
_STRIPE_KEYS = {
    "n": "sets n_g = n_p = n (blocks)",
    "n_g": "groove width (blocks; default n_p)",
    "n_p": "contact width (blocks; default n_g)",
}


# ----------------------------------------------------------------------------------------------
# Reading the values of a [surface] table
# ----------------------------------------------------------------------------------------------


def _read_stripes(pattern: Pattern, values: dict[str, Any]) -> tuple[dict[str, Any], dict[str, str]]:
    """n_g and n_p from ``n`` (n_g = n_p = n) or from n_g and/or n_p (one given: the other equal,
    as in the paper), with the key the user wrote for each."""
    if "n" in values:
        if "n_g" in values or "n_p" in values:
            raise ConfigError("surface.n", "give either n (n_g = n_p = n) or n_g and n_p, not both")
        n = feature_size("surface.n", values["n"])
        return {"n_g": n, "n_p": n}, {"n_g": "n", "n_p": "n"}
    if "n_g" in values or "n_p" in values:
        kg = "n_g" if "n_g" in values else "n_p"
        kp = "n_p" if "n_p" in values else "n_g"
        out = {
            "n_g": feature_size(f"surface.{kg}", values[kg]),
            "n_p": feature_size(f"surface.{kp}", values[kp]),
        }
        return out, {"n_g": kg, "n_p": kp}
    raise ConfigError(
        "surface.n",
        f"pattern '{pattern.name}' needs a size: n (blocks, n_g = n_p = n) "
        f"or n_g and n_p, integers in [1, {MAX_SIZE}]",
    )


def _stripes(n: int, n_p: int, n_g: int, shift=0) -> np.ndarray:
    """Contact along one axis: ``n_p`` contact, ``n_g`` groove, repeated, contact from index ``shift``."""
    k = np.arange(n) - shift
    return (k % (n_p + n_g)) < n_p


def _too_big(key: str, value: int, limit_name: str, limit: int, what: str) -> ConfigError:
    return ConfigError(
        key,
        f"{value} blocks is not smaller than {limit_name} = {limit}, so the mesh "
        f"would have {what}; allowed range 1 <= {key.split('.')[-1]} <= {limit - 1}",
    )


def _n_p_key(given_as: Mapping[str, str] | None) -> str:
    """The key at fault when n_p is too large: the one the user wrote (n, n_g or n_p)."""
    return f"surface.{(given_as or {}).get('n_p', 'n_p')}"


# ----------------------------------------------------------------------------------------------
# The patterns
# ----------------------------------------------------------------------------------------------


@register(
    "smooth",
    keys={},
    positional=(),
    description="every block in contact",
    examples=("smooth",),
)
def smooth(nx: int, ny: int) -> np.ndarray:
    """The non-patterned surface: every block in contact."""
    return np.ones((nx, ny), dtype=bool)


@register(
    "transversal_grooves",
    keys=_STRIPE_KEYS,
    positional=("n_g", "n_p"),
    alone="n",
    read=_read_stripes,
    description="grooves perpendicular to x: contact stripes n_p wide along x, grooves n_g (figure 3a)",
    examples=("transversal_grooves:n=4",),
)
def transversal_grooves(
    nx: int, ny: int, n_g: int, n_p: int | None = None, *, given_as: Mapping[str, str] | None = None
) -> np.ndarray:
    """Grooves perpendicular to x (figure 3a): contact where ``(i mod (n_p + n_g)) < n_p``.

    Contact stripes are ``n_p`` blocks wide along x, grooves ``n_g`` wide; ``n_p`` defaults to
    ``n_g`` (the paper's n_g = n_p), giving ``(i // n) % 2 == 0``. Contact fraction
    n_p / (n_p + n_g) when the period divides nx. ``given_as`` maps n_g and n_p to the keys the
    user wrote (e.g. ``n``), to name them in errors.
    """
    nx, ny = mesh_size(nx, ny)
    s = feature_sizes(n_g=n_g, n_p=n_g if n_p is None else n_p)
    if s["n_p"] >= nx:
        raise _too_big(_n_p_key(given_as), s["n_p"], "nx", nx, "no groove")
    return np.ascontiguousarray(np.broadcast_to(_stripes(nx, s["n_p"], s["n_g"])[:, None], (nx, ny)))


@register(
    "longitudinal_grooves",
    keys=_STRIPE_KEYS,
    positional=("n_g", "n_p"),
    alone="n",
    read=_read_stripes,
    description="grooves along x: contact stripes n_p wide along y, grooves n_g (figure 3b)",
    examples=("longitudinal_grooves:4",),
)
def longitudinal_grooves(
    nx: int, ny: int, n_g: int, n_p: int | None = None, *, given_as: Mapping[str, str] | None = None
) -> np.ndarray:
    """Grooves along x, i.e. perpendicular to y (figure 3b): contact where ``(j mod (n_p + n_g)) < n_p``.

    On a square mesh this is the transpose of :func:`transversal_grooves`.
    """
    nx, ny = mesh_size(nx, ny)
    s = feature_sizes(n_g=n_g, n_p=n_g if n_p is None else n_p)
    if s["n_p"] >= ny:
        raise _too_big(_n_p_key(given_as), s["n_p"], "ny", ny, "no groove")
    return np.ascontiguousarray(np.broadcast_to(_stripes(ny, s["n_p"], s["n_g"])[None, :], (nx, ny)))


@register(
    "square_cavities",
    keys=_STRIPE_KEYS,
    positional=("n_g", "n_p"),
    alone="n",
    read=_read_stripes,
    description="n_g x n_g cavities spaced by walls n_p wide (figure 3c)",
    examples=("square_cavities:n=10",),
)
def square_cavities(
    nx: int, ny: int, n_g: int, n_p: int | None = None, *, given_as: Mapping[str, str] | None = None
) -> np.ndarray:
    """Square cavities n_g x n_g separated by walls n_p wide (figure 3c).

    Detached where both the x stripe and the y stripe are grooves; for n_g = n_p = n that is
    ``(i // n)`` and ``(j // n)`` both odd, contact 3/4 when 2n divides the mesh.
    """
    nx, ny = mesh_size(nx, ny)
    s = feature_sizes(n_g=n_g, n_p=n_g if n_p is None else n_p)
    if s["n_p"] >= min(nx, ny):
        raise _too_big(_n_p_key(given_as), s["n_p"], "min(nx, ny)", min(nx, ny), "no cavity")
    ax = _stripes(nx, s["n_p"], s["n_g"])
    ay = _stripes(ny, s["n_p"], s["n_g"])
    return ax[:, None] | ay[None, :]


@register(
    "square_pillars",
    keys=_STRIPE_KEYS,
    positional=("n_g", "n_p"),
    alone="n",
    read=_read_stripes,
    description="n_p x n_p pillars spaced by gaps n_g wide (figure 3d)",
    examples=("square_pillars:n_g=4,n_p=2",),
)
def square_pillars(
    nx: int, ny: int, n_g: int, n_p: int | None = None, *, given_as: Mapping[str, str] | None = None
) -> np.ndarray:
    """Square pillars n_p x n_p separated by gaps n_g wide (figure 3d).

    Contact where both the x stripe and the y stripe are contact; for n_g = n_p = n that is
    ``(i // n)`` and ``(j // n)`` both even, contact 1/4 when 2n divides the mesh.
    """
    nx, ny = mesh_size(nx, ny)
    s = feature_sizes(n_g=n_g, n_p=n_g if n_p is None else n_p)
    if s["n_p"] >= max(nx, ny):
        raise _too_big(_n_p_key(given_as), s["n_p"], "max(nx, ny)", max(nx, ny), "no gap")
    ax = _stripes(nx, s["n_p"], s["n_g"])
    ay = _stripes(ny, s["n_p"], s["n_g"])
    return ax[:, None] & ay[None, :]


def _n_in(key: str, value: Any, period: int) -> int:
    """The tread's shift: 1 <= n_in < n_g + n_p (a shift by a whole period is no shift)."""
    try:
        return feature_size(key, value, 1, period - 1)
    except ConfigError as exc:
        raise ConfigError(
            key, f"{exc.message}; the shift must be smaller than the period n_g + n_p = {period}"
        ) from None


def _read_tread(pattern: Pattern, values: dict[str, Any]) -> tuple[dict[str, Any], dict[str, str]]:
    out, given_as = _read_stripes(pattern, values)
    for k in ("n_d", "n_in"):
        if k not in values:
            raise ConfigError(
                f"surface.{k}",
                "pattern 'tread' needs n_g, n_d and n_in (integers >= 1, blocks), e.g. s6_10_4",
            )
    out["n_d"] = feature_size("surface.n_d", values["n_d"])
    out["n_in"] = _n_in("surface.n_in", values["n_in"], out["n_g"] + out["n_p"])
    reading = values.get("reading", TREAD_READINGS[0])
    if reading not in TREAD_READINGS:
        raise ConfigError(
            "surface.reading",
            f"must be one of {', '.join(TREAD_READINGS)} (figure 6 read three ways), got {reading!r}",
        )
    if reading == "ratchet" and out["n_d"] < 2:
        raise ConfigError("surface.n_d", "a ratchet tooth needs a width n_d >= 2 blocks (its inclined edge)")
    if reading != TREAD_READINGS[0]:  # the default reading stays out of the table: old run keys hold
        out["reading"] = reading
    return out, given_as


# How figure 6 (not available) is read: the winding edge as staggered segments (the default), as
# ratchet teeth with one inclined edge, or as a meander whose segments are joined by strokes.
TREAD_READINGS = ("staggered", "ratchet", "meander")


def _label_tread(c: dict[str, Any]) -> str:
    reading = f", {c['reading']}" if "reading" in c else ""
    if c["n_g"] == c["n_p"]:
        sizes = f"n_g={c['n_g']} n_d={c['n_d']} n_in={c['n_in']}{reading}"
        return f"tread s{c['n_g']}_{c['n_d']}_{c['n_in']} ({sizes})"
    return f"tread n_g={c['n_g']} n_p={c['n_p']} n_d={c['n_d']} n_in={c['n_in']}{reading}"


@register(
    "tread",
    keys={
        **_STRIPE_KEYS,
        "n_d": "length along y of the segments shifted in turn, the ratchet width (blocks)",
        "n_in": "shift along x of every other segment, the ratchet depth (blocks)",
        "reading": "how figure 6 is read: staggered (default), ratchet or meander",
    },
    positional=("n_g", "n_d", "n_in"),
    read=_read_tread,
    label=_label_tread,
    name_form="s<n_g>_<n_d>_<n_in>",
    description="winding tread: transversal grooves whose edges meander (figure 6, table 7)",
    examples=("s6_10_4", "tread:20,4,10"),
)
def tread(
    nx: int,
    ny: int,
    n_g: int,
    n_d: int,
    n_in: int,
    n_p: int | None = None,
    reading: str = "staggered",
    *,
    given_as: Mapping[str, str] | None = None,
) -> np.ndarray:
    """Winding tread ``s<n_g>_<n_d>_<n_in>`` (paper figure 6, table 7).

    Our reading of figure 6 (the figure itself is not available): transversal grooves
    (n_g = n_p by default) whose edges follow a square-wave meander. Along y the surface is cut
    into segments ``n_d`` blocks long ("ratchet width", transversal to the sliding direction x); on
    every other segment the whole stripe pattern is shifted by ``n_in`` blocks along x ("ratchet
    depth", indentation)::

        contact[i, j] = ((i - s_j) mod (n_p + n_g)) < n_p,   s_j = n_in if (j // n_d) is odd else 0

    Both edges of each pawl are shifted together, so grooves keep the width n_g and pawls the width
    n_p everywhere, and the contact fraction stays n_p / (n_p + n_g) = 1/2 (exactly, column by
    column, when the period divides nx), as the paper states. Segment 0 (j < n_d) is unshifted, so
    contact starts at i = j = 0. With n_in >= n_p the shifted pawls no longer overlap the unshifted
    ones and the pawls break into staggered rectangles. ``n_in`` must be in [1, n_p + n_g - 1]
    (a shift by a whole period is no shift).

    ``reading`` (:data:`TREAD_READINGS`) reads figure 6 otherwise, both edges still shifted together:

    - ``"ratchet"``: teeth with one inclined edge: over each segment of ``n_d`` rows the shift
      rises row by row from 0 to ``n_in``, s_j = (j mod n_d) n_in // (n_d - 1), then drops back
      (a sawtooth edge; contact 1/2 as above);
    - ``"meander"``: the staggered segments joined by inclined strokes: the shift moves to its
      new value over the first L = min(n_d, n_in) rows of each segment, by n_in / L per row (45
      degrees where n_in <= n_d), instead of jumping: pawls and grooves wind as strips of
      constant width (contact 1/2 as above).
    """
    nx, ny = mesh_size(nx, ny)
    s = feature_sizes(n_g=n_g, n_p=n_g if n_p is None else n_p, n_d=n_d)
    period = s["n_p"] + s["n_g"]
    s["n_in"] = _n_in("surface.n_in", n_in, period)
    if s["n_p"] >= nx:
        raise _too_big(_n_p_key(given_as), s["n_p"], "nx", nx, "no groove")
    if s["n_d"] >= ny:
        raise _too_big("surface.n_d", s["n_d"], "ny", ny, "no shifted segment (plain grooves)")
    j = np.arange(ny)
    i = np.arange(nx)[:, None]
    if reading == "ratchet":
        shift = (j % s["n_d"]) * s["n_in"] // (s["n_d"] - 1)
        return ((i - shift[None, :]) % period) < s["n_p"]
    shift = ((j // s["n_d"]) % 2) * s["n_in"]
    if reading == "meander":  # the first L rows of each segment move from the last shift to its own
        ramp = min(s["n_d"], s["n_in"])
        t = j % s["n_d"]
        step = np.minimum(t + 1, ramp) * s["n_in"] // ramp  # rises to n_in over the ramp
        shift = np.where((j // s["n_d"]) % 2 == 1, step, s["n_in"] - step)
    return ((i - shift[None, :]) % period) < s["n_p"]


@register(
    "rectangular_pillars",
    keys={
        "n_px": "pillar length along x (blocks)",
        "n_py": "pillar width along y (blocks)",
        "n_gx": "gap between pillars along x (blocks)",
        "n_gy": "gap between pillars along y (blocks)",
    },
    positional=("n_px", "n_py", "n_gx", "n_gy"),
    description="n_px x n_py pillars with gaps n_gx along x and n_gy along y (figure 8, table 8)",
    examples=("rectangular_pillars:8,2,4,4",),
)
def rectangular_pillars(nx: int, ny: int, n_px: int, n_py: int, n_gx: int, n_gy: int) -> np.ndarray:
    """Rectangular pillars n_px x n_py with gaps n_gx along x and n_gy along y (figure 8, table 8).

    Contact where ``(i mod (n_px + n_gx)) < n_px`` and ``(j mod (n_py + n_gy)) < n_py``: the first
    pillar covers i < n_px, j < n_py. Contact fraction n_px n_py / ((n_px + n_gx)(n_py + n_gy)) when
    the periods divide the mesh. The paper's sets are in :data:`TABLE_8`.
    """
    nx, ny = mesh_size(nx, ny)
    s = feature_sizes(n_px=n_px, n_py=n_py, n_gx=n_gx, n_gy=n_gy)
    if s["n_px"] >= nx and s["n_py"] >= ny:
        raise ConfigError(
            "surface.n_px",
            f"one pillar of {s['n_px']} x {s['n_py']} blocks covers the whole "
            f"{nx} x {ny} mesh; allowed: n_px < nx = {nx} or n_py < ny = {ny}",
        )
    ax = _stripes(nx, s["n_px"], s["n_gx"])
    ay = _stripes(ny, s["n_py"], s["n_gy"])
    return ax[:, None] & ay[None, :]


# ----------------------------------------------------------------------------------------------
# Any mask: an array, a .npy file or an image
# ----------------------------------------------------------------------------------------------


def _boolean(key: str, value: Any) -> bool:
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, str) and value.strip().lower() in ("true", "false", "yes", "no", "1", "0"):
        return value.strip().lower() in ("true", "yes", "1")
    if isinstance(value, (int, np.integer)) and value in (0, 1):
        return bool(value)
    raise ConfigError(key, f"must be true or false, got {value!r}")


def _read_mask(pattern: Pattern, values: dict[str, Any]) -> tuple[dict[str, Any], dict[str, str]]:
    """Exactly one of file and array; a threshold for image files only (default 0.5)."""
    if ("file" in values) == ("array" in values):
        raise ConfigError(
            "surface.file", "pattern 'mask' needs exactly one of file (a .npy or image path) and array"
        )
    out: dict[str, Any] = {}
    if "file" in values:
        f = values["file"]
        if not isinstance(f, (str, os.PathLike)) or not os.fspath(f).strip():
            raise ConfigError("surface.file", f"expected a path to a .npy or image file, got {f!r}")
        out["file"] = os.fspath(f)
        if isinstance(out["file"], bytes) or not out["file"].isprintable():
            shown = os.fsencode(out["file"]).decode("utf-8", "backslashreplace")
            raise ConfigError(
                "surface.file",
                f"{shown}: the path is not valid UTF-8 text (or holds control characters), and a run "
                "records its mask file as text (config.toml, result.nc); rename the file or its folder",
            )
        if Path(out["file"]).suffix.lower() != ".npy":
            out["threshold"] = grey_threshold(values.get("threshold", 0.5))
        elif "threshold" in values:
            raise ConfigError("surface.threshold", f"applies to image files only, not to {out['file']}")
    else:
        if "threshold" in values:
            raise ConfigError("surface.threshold", "applies to image files only, not to an array")
        out["array"] = values["array"]
    out["invert"] = _boolean("surface.invert", values.get("invert", False))
    return out, {}


def _label_mask(c: dict[str, Any]) -> str:
    inv = " inverted" if c["invert"] else ""
    if "file" in c:
        thr = f" threshold={c['threshold']:g}" if "threshold" in c else ""
        return f"mask {c['file']}{thr}{inv}"
    return f"mask (array){inv}"


@register(
    "mask",
    keys={
        "file": "a .npy array [i, j] or an image of nx x ny pixels, contact dark, y up",
        "array": "an array [i, j] of shape (nx, ny), bool or 0/1, True = contact",
        "threshold": "grey level in [0, 1] below which an image pixel is contact (default 0.5)",
        "invert": "swap contact and non-contact (default false)",
    },
    positional=("file",),
    read=_read_mask,
    label=_label_mask,
    description="any mask: a NumPy array, a .npy file or an image",
    examples=("mask:file=m.png,threshold=0.4", "m.npy"),
)
def mask(
    nx: int,
    ny: int,
    *,
    file: str | os.PathLike | None = None,
    array: Any = None,
    threshold: float | None = None,
    invert: bool = False,
    base_dir: str | os.PathLike | None = None,
) -> np.ndarray:
    """A given mask: ``array`` (:func:`~springblock.surface.masks.from_array`) unless ``file`` is
    given (:func:`~springblock.surface.masks.from_file`); a relative ``file`` is taken relative to
    ``base_dir`` when given, else to the working directory."""
    if file is None:
        return from_array(array, nx, ny, invert=invert)
    path = Path(file).expanduser()
    if base_dir is not None and not path.is_absolute():
        path = Path(base_dir) / path
    return from_file(path, nx, ny, threshold=threshold, invert=invert)


# The built-in pattern names, in the order of the paper (the registry may hold more).
PATTERNS = tuple(p.name for p in registered())
