"""The sliding angles of a scan: ``"0:180:15"``, ``"0,45,90"`` or numbers, read into degrees.

:func:`parse_angles` reads what ``springblock polar --angles`` and the ``angles`` of a design
objective take; every angle is checked against the range that
:class:`~springblock.model.params.Parameters` allows for ``sliding_angle``.
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from typing import Any

import numpy as np

from springblock.errors import ConfigError

__all__ = ["ANGLE_LIMIT", "DEFAULT_ANGLES", "MAX_ANGLES", "parse_angles"]

# The range of a sliding angle [deg], as Parameters checks it.
ANGLE_LIMIT = 360.0
# More angles than this is a mistyped step rather than a scan (0:180:0.001 would be 180 001 runs).
MAX_ANGLES = 3601
# The default scan: 0 to 180 deg every 15 deg (13 angles). On a pattern that a half turn maps onto
# itself, theta + 180 deg is the same run as theta turned round (up to which block has which
# threshold), so half a turn shows every direction; other patterns need the full turn.
DEFAULT_ANGLES = "0:180:15"
# Angles made from a range are rounded to this many decimals, so that 0:1:0.1 gives 0.3 and not
# 0.30000000000000004, and a range and the list it stands for give the same runs (the same keys).
_DECIMALS = 9
_NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"


def parse_angles(text: str | float | Sequence[float]) -> tuple[float, ...]:
    """The sliding angles [deg] that ``text`` stands for, in order.

    ``"start:stop:step"`` is the grid start, start + step, ... up to stop, stop included when it
    falls on the grid (``"0:180:15"`` is the 13 angles 0, 15, ..., 180; ``"180:0:-45"`` runs
    down); ``"0,45,90"`` (or a sequence of numbers) is a list; a single number is one angle.
    Every angle is in [-360, 360] deg and appears once; a step of 0, a step that leads away from
    stop, or more than :data:`MAX_ANGLES` angles is a ConfigError.
    """
    if isinstance(text, str):
        values = _parse_text(text.strip())
    elif isinstance(text, bool):
        raise ConfigError("angles", f"expected a range start:stop:step or a list, got {text!r}")
    elif isinstance(text, (int, float, np.integer, np.floating)):
        values = [float(text)]
    else:
        try:
            values = [_number(v) for v in text]
        except TypeError:
            raise ConfigError("angles", f"expected a range start:stop:step or a list, got {text!r}") from None
    if not values:
        raise ConfigError("angles", "no angle given; expected e.g. 0:180:15 or 0,45,90")
    for a in values:
        if not (math.isfinite(a) and -ANGLE_LIMIT <= a <= ANGLE_LIMIT):
            raise ConfigError("angles", f"every angle must be in [-360, 360] deg, got {a:g}")
    seen: set[float] = set()
    for a in values:
        if a in seen:
            raise ConfigError("angles", f"the angle {a:g} deg is given twice; give each angle once")
        seen.add(a)
    return tuple(values)


def _number(v: Any) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)):
        raise ConfigError("angles", f"expected numbers (degrees), got {v!r}")
    return float(v)


def _parse_text(text: str) -> list[float]:
    usage = "expected start:stop:step (e.g. 0:180:15) or a list (e.g. 0,45,90), in degrees"
    if ":" in text:
        parts = [p.strip() for p in text.split(":")]
        if len(parts) != 3 or not all(re.fullmatch(_NUMBER, p) for p in parts):
            raise ConfigError("angles", f"{usage}, got {text!r}")
        start, stop, step = (float(p) for p in parts)
        for name, x in (("start", start), ("stop", stop)):
            if not (math.isfinite(x) and -ANGLE_LIMIT <= x <= ANGLE_LIMIT):
                raise ConfigError("angles", f"the {name} {x:g} of {text!r} is outside [-360, 360] deg")
        if not (math.isfinite(step) and step != 0):
            raise ConfigError("angles", f"the step of {text!r} must be a number other than 0")
        span = (stop - start) / step
        if span < 0:
            raise ConfigError(
                "angles",
                f"the step {step:g} of {text!r} leads away from the stop; give it the sign of stop - start",
            )
        # stop is on the grid when span is a whole number up to rounding (0:1:0.1 gives 10.000000000000002)
        count = math.floor(span + 1e-9) + 1
        if count > MAX_ANGLES:
            raise ConfigError("angles", f"{text!r} makes {count} angles, at most {MAX_ANGLES} are allowed")
        return [round(start + k * step, _DECIMALS) + 0.0 for k in range(count)]  # + 0.0: no -0.0
    parts = [p.strip() for p in text.split(",")]
    if not all(re.fullmatch(_NUMBER, p) for p in parts):
        raise ConfigError("angles", f"{usage}, got {text!r}")
    if len(parts) > MAX_ANGLES:
        raise ConfigError("angles", f"{len(parts)} angles given, at most {MAX_ANGLES} are allowed")
    return [float(p) + 0.0 for p in parts]
