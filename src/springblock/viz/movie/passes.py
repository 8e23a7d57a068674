"""The run behind a movie, made in two passes so that its snapshots span the rupture window.

The rupture window (:mod:`springblock.viz.movie.window`) is known only once a run has been made,
so :func:`simulate_for_movie` runs twice:

1. a first pass without snapshots, stopped at full detachment, gives the times of the static
   peak t_peak and of full detachment t_full (:attr:`Result.coefficients`);
2. the same run again (same parameters and seed, hence the same trajectory: snapshot times
   change only what is copied out) with ``snapshot_times`` spread evenly over the window
   [t_peak - D, t_full + D/2], D = t_full - t_peak (:func:`~springblock.viz.movie.window.auto_window`),
   stopped at the last snapshot (so its Result has no (mu_d)_M).

The second pass is checked against the first (:func:`check_repeat`: the same static-peak and
full-detachment steps and the same mu(t) series, or a warning). The one difference allowed is the
last bit of the peak value (mu_s)_M: a snapshot step inside an interval that the exact event skip
(docs/model.md section 5.3) would jump over is computed as an ordinary step, whose force sum can
round differently from the skip's extrapolation. With an explicit window only the second pass is
run. The configuration's own ``run.snapshot_times`` are replaced by the movie's.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Callable

import numpy as np

from springblock.errors import ConfigError, SpringblockError
from springblock.viz.movie.window import DEFAULT_FRAMES, MS, auto_window, check_frames, frame_times

MAX_SNAPSHOT_BYTES = 2 * 1024**3  # field snapshots kept in memory for one movie


def simulate_for_movie(
    params,
    contact=None,
    *,
    frames: int = DEFAULT_FRAMES,
    window: tuple[float, float] | None = None,
    progress: bool = False,
    say: Callable[[str], None] | None = None,
    maps=None,
):
    """Run ``params`` (on the mask ``contact``, with the per-block ``maps``, a
    :class:`~springblock.model.maps.Maps` or None) with ``frames`` snapshots over the rupture
    window; return the Result.

    With ``window=None`` the window comes from a first pass (see the module docstring) and the
    second pass is checked to repeat it step for step; with an explicit (t0, t1) only one pass
    is run. Either pass stops as soon as what the movie needs is there: the Result's series end
    at the last frame (so its (mu_d)_M is not defined). Parameters' own ``snapshot_times`` are
    replaced.
    """
    from springblock.engine.run import Run

    check_frames(frames)
    need = frames * 7 * 8 * params.nx * params.ny
    if need > MAX_SNAPSHOT_BYTES:
        raise ConfigError(
            "--frames",
            f"{frames} snapshots of {params.nx} x {params.ny} blocks need "
            f"{need / 1024**3:.1f} GiB; use at most "
            f"{MAX_SNAPSHOT_BYTES // (7 * 8 * params.nx * params.ny)} frames",
        )
    say = say or (lambda _msg: None)
    h = params.time_step
    first = None
    if window is None:
        say("pass 1/2: locating the static peak and full detachment")
        run = Run(params.replace(snapshot_times=()), contact, maps=maps)
        _advance(run, None, progress, "pass 1/2")  # the kernel returns at full detachment
        first = run.result()
        c = first.coefficients
        if c.t_full is None:
            raise SpringblockError(
                f"cannot choose the movie window automatically: {c.status_s}; give --window T0:T1"
            )
        window = auto_window(c.t_peak, c.t_full, run.n_end * h)
        say(
            f"static peak at {c.t_peak * MS:.5g} ms, full detachment at {c.t_full * MS:.5g} ms: "
            f"window {window[0] * MS:.5g} - {window[1] * MS:.5g} ms"
        )
    times = frame_times(window, frames)
    run = Run(params.replace(snapshot_times=times), contact, maps=maps)
    last = int(run.snap_steps[-1]) if len(run.snap_steps) else 0
    say(("pass 2/2: " if first is not None else "") + f"{len(run.snap_steps)} snapshots")
    _advance(run, last + 1, progress, "pass 2/2" if first is not None else "run")
    result = run.result()
    if first is not None:
        check_repeat(first, result)
    return result


def check_repeat(first, second) -> None:
    """Warn if the second pass did not repeat the first: same static peak and full detachment
    steps, same series, the peak value to rounding. (A snapshot that falls inside an interval
    the event skip would jump over makes the kernel compute that step's forces directly
    instead of by the skip's linear extrapolation: the trajectory stays the same, but mu at that
    step can differ in the last bit, and so can (mu_s)_M when the peak is that step.)"""
    import warnings

    a, b = first.stats, second.stats
    problems = [
        f"{key} {a[key]} != {b[key]}" for key in ("peak_step", "full_detachment_step") if a[key] != b[key]
    ]
    if not math.isclose(a["mu_peak"], b["mu_peak"], rel_tol=1e-12, abs_tol=0.0):
        problems.append(f"mu_peak {a['mu_peak']!r} != {b['mu_peak']!r}")
    n = min(len(first.series["mu"]), len(second.series["mu"]))
    # to rounding: a snapshot step inside a skipped interval differs in the last bit (above)
    if not np.allclose(first.series["mu"][:n], second.series["mu"][:n], rtol=1e-12, atol=0.0, equal_nan=True):
        problems.append("mu(t) series differ")
    if problems:
        warnings.warn(
            "the second pass of the movie did not repeat the first ("
            + "; ".join(problems)
            + "); the movie shows the second",
            RuntimeWarning,
            stacklevel=3,
        )


def _full_index() -> int:
    from springblock.engine import kernels as K

    return K.I_FULL_STEP


def _last_step(run, stop: int | None) -> int:
    return run.n_end if stop is None else min(stop, run.n_end)


def _advance(run, stop: int | None, progress: bool, desc: str) -> None:
    """Advance ``run`` to step ``stop`` (None: to full detachment, where the kernel returns, or
    to the end of the run), in chunks that keep a progress bar alive."""
    h = run.params.time_step
    chunk = max(64, int(2e7 // run.contact.size))
    bar = None
    if progress:
        from tqdm.auto import tqdm  # the notebook form in Jupyter, the terminal one elsewhere

        bar = tqdm(
            total=_last_step(run, stop) * h,
            unit="s",
            unit_scale=True,
            delay=2.0,
            desc=desc,
            bar_format="{l_bar}{bar}| {n:.3g}/{total:.3g} s simulated [{elapsed}]",
            file=sys.stderr,
        )
    try:
        while not run.done and (run.step < stop if stop is not None else run.istat[_full_index()] < 0):
            target = run.step + chunk
            run.advance(target if stop is None else min(target, stop))
            if bar is not None:
                bar.total = _last_step(run, stop) * h
                bar.n = run.step * h
                bar.refresh()
    finally:
        if bar is not None:
            bar.total = bar.n = run.step * h  # the pass ends here, whatever the run's end was
            bar.refresh()
            bar.close()
