"""The checks that the length of a run decides (:func:`check_run_length`), for
:class:`~springblock.model.params.Parameters`: a duration of at least one step, and every snapshot
time within the run.
"""

from __future__ import annotations

import math
from typing import Any

from springblock.errors import ConfigError


def check_run_length(p: Any) -> None:
    """What the length of the run decides: a duration of at least one step, and every snapshot
    time within the run, so that nothing asked for is dropped or stretched without a word. A run
    of fixed ``duration`` ends there; otherwise ``max_duration``, when given, is the latest end."""
    h = p.time_step
    fixed = p.duration is not None
    for key in ("duration",) if fixed else ("kinetic_duration", "max_duration"):
        t = getattr(p, key)
        # a duration written as the step itself may differ in its last bit
        if t is not None and not t >= h * (1.0 - 1e-12):
            raise ConfigError(
                key, f"{t:g} s is shorter than one time step ({h:g} s); allowed range >= time_step"
            )
    end_key = "duration" if fixed else "max_duration"
    end = getattr(p, end_key)
    if end is None:  # the end comes with full detachment, after the run (see springblock.rundir)
        return
    steps = end / h
    if not math.isfinite(steps):  # too many to count; the budget (engine/budget.py) allows 1e10
        raise ConfigError(
            end_key, f"{end:g} s is more steps of {h:g} s than can be counted; allowed range <= 1e10 steps"
        )
    n_end = round(steps)
    for t in p.snapshot_times:
        if not round(t / h) <= n_end:
            raise ConfigError(
                "snapshot_times",
                f"{t:g} s is after the end of the run ({end_key} {end:g} s); "
                f"allowed range 0 <= t <= {end_key}",
            )
