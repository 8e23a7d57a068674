"""Whole movies from one call: :func:`make_movie` (``springblock movie``) and the paper's videos 1-4.

From a configuration the run is made twice (:mod:`springblock.viz.movie.passes`); a saved result
(``RESULT.nc``) is shown as it is. Every argument is checked before any time is spent.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from springblock.errors import ConfigError
from springblock.viz.movie.encode import (
    DEFAULT_FPS,
    MovieReport,
    check_fps,
    check_output,
    check_writable,
    write_frame_png,
    write_movie,
)
from springblock.viz.movie.fields import field_spec
from springblock.viz.movie.frames import frames_from_dataset, frames_from_result, load_dataset, nearest_frame
from springblock.viz.movie.passes import simulate_for_movie
from springblock.viz.movie.window import DEFAULT_FRAMES, MS, check_frames, parse_window


def make_movie(
    source: Any = None,
    out: str | os.PathLike = "movie.mp4",
    *,
    field: str = "deformation",
    frames: int | None = None,
    window: tuple[float, float] | str | None = None,
    fps: float = DEFAULT_FPS,
    overrides: Sequence[str] = (),
    seed: int | None = None,
    progress: bool = False,
    say: Callable[[str], None] | None = None,
    save_result: str | os.PathLike | None = None,
    title: str | None = None,
) -> MovieReport:
    """``springblock movie`` as a function.

    ``source`` is a TOML configuration path, a RESULT.nc path, a :class:`~springblock.model.config.RunConfig`,
    or None (the default configuration); ``overrides`` are ``key=value`` strings as for
    ``springblock run --set``. Every argument is checked before the simulation starts.
    """
    from springblock.model import config as cfg

    say = say or (lambda _msg: None)
    field_spec(field)
    win = parse_window(window)
    if frames is not None:
        check_frames(frames)
    path = check_output(out)
    check_fps(fps)
    if isinstance(source, (str, os.PathLike)) and Path(source).suffix.lower() == ".nc":
        if overrides or seed is not None:
            raise ConfigError(
                "--set", "a saved result is shown as it is: --set and --seed apply to a configuration only"
            )
        if save_result is not None:
            raise ConfigError("--save-result", "the input is already a saved result")
        ds = load_dataset(source)
        mf = frames_from_dataset(ds, field, frames=frames, window=win, title=title, source=str(source))
    else:
        from springblock.surface import describe

        rc = source if isinstance(source, cfg.RunConfig) else cfg.load(source, overrides, seed)
        if save_result is not None:
            _check_result_path(save_result)
        contact = rc.contact()
        result = simulate_for_movie(
            rc.params,
            contact,
            frames=frames or DEFAULT_FRAMES,
            window=win,
            progress=progress,
            say=say,
            maps=rc.maps,  # a composite surface is filmed as it is run
        )
        result.attrs["surface_description"] = describe(rc.surface) + (
            " with maps of " + ", ".join(rc.maps.given()) if rc.maps else ""
        )
        if save_result is not None:
            result.save(save_result)
            say(f"wrote {save_result}")
        mf = frames_from_result(result, field, title=title)
    say(f"rendering {len(mf.times)} frames of {field} ({mf.window[0] * MS:.5g} - {mf.window[1] * MS:.5g} ms)")
    return write_movie(mf, path, fps=fps, progress=progress)


def _check_result_path(path) -> None:
    path = Path(path)
    if path.suffix.lower() != ".nc":
        raise ConfigError("--save-result", f"{path}: expected a file name ending in .nc")
    check_writable("--save-result", path)


# ----- the paper's videos -----


@dataclass(frozen=True)
class PaperVideo:
    """One of the paper's videos: its contact pattern (a surface spec), the field shown, its
    caption and the mesh N of the quick version."""

    name: str
    surface: str
    field: str
    caption: str
    quick_n: int


PAPER_VIDEOS: dict[str, PaperVideo] = {
    "video1": PaperVideo(
        "video1",
        "smooth",
        "deformation",
        "Video 1: rupture of a smooth surface, longitudinal deformation Delta/l_x",
        32,
    ),
    "video2": PaperVideo(
        "video2",
        "square_cavities:n=10",
        "stress_x",
        "Video 2: square cavities n_g = 10, longitudinal stress sigma_x/P",
        40,
    ),
    "video3": PaperVideo(
        "video3",
        "transversal_grooves:n=2",
        "stress_x",
        "Video 3: transversal grooves n_g = 2, longitudinal stress sigma_x/P",
        32,
    ),
    "video4": PaperVideo(
        "video4",
        "longitudinal_grooves:n=2",
        "stress_x",
        "Video 4: longitudinal grooves n_g = 2, longitudinal stress sigma_x/P",
        32,
    ),
}
PAPER_N = 120
# 5k + 1 frames: one of them falls on the static peak (see auto_window), the poster frame.
PAPER_FRAMES, QUICK_FRAMES = 101, 26
PAPER_FPS, QUICK_FPS = 12.0, 8.0


def paper_video(
    name: str,
    out_dir: str | os.PathLike,
    quick: bool = False,
    *,
    progress: bool = False,
    say: Callable[[str], None] | None = None,
    seed: int = 0,
) -> list[Path]:
    """Render the paper's video ``name`` ("video1".."video4") into ``out_dir``.

    The paper's default parameters on N x N blocks, N = 120 (quick: 32, 40 for the cavities,
    with fewer frames), sliding along x. Writes ``<name>.mp4`` and ``<name>.png``, the frame
    closest to the static peak; returns both paths.
    """
    from springblock.model import config as cfg

    if name not in PAPER_VIDEOS:
        raise ConfigError("video", f"unknown paper video {name!r}; allowed: {', '.join(PAPER_VIDEOS)}")
    v = PAPER_VIDEOS[name]
    n = v.quick_n if quick else PAPER_N
    out_dir = Path(out_dir)
    movie = out_dir / f"{name}.mp4"
    check_output(movie)
    rc = cfg.resolve({"mesh": {"n": n}, "run": {"seed": seed}}, [f"surface={v.surface}"])
    say = say or (lambda _msg: None)
    say(f"{v.caption}: {n} x {n} blocks")
    contact = rc.contact()
    result = simulate_for_movie(
        rc.params, contact, frames=QUICK_FRAMES if quick else PAPER_FRAMES, progress=progress, say=say
    )
    from springblock.surface import describe

    surface = describe(rc.surface)
    result.attrs["surface_description"] = surface
    surface = "smooth surface" if surface == "smooth" else surface
    mf = frames_from_result(
        result, v.field, title=f"{v.caption.split(':')[0]}: {surface}, {n} x {n} blocks, seed {seed}"
    )
    write_movie(mf, movie, fps=QUICK_FPS if quick else PAPER_FPS, progress=progress)
    poster = write_frame_png(mf, nearest_frame(mf, mf.t_peak), out_dir / f"{name}.png")
    return [movie, poster]
