"""A run as a task: a fully resolved configuration that any executor can run anywhere.

A :class:`RunSpec` is plain, picklable data (parameters and a canonical surface spec); its
:meth:`~RunSpec.key` is a hash of the fully resolved configuration, the identity of a run in a
store or a sweep; :func:`execute` turns it into a :class:`~springblock.observe.result.Result`.
:func:`compile_kernels` readies the compiled kernels before a run, so that its wall time is its own.
"""

from __future__ import annotations

import hashlib
import json
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from springblock import surface as _surface
from springblock.errors import SpringblockError
from springblock.model.maps import Maps
from springblock.model.params import Parameters


@dataclass(frozen=True)
class RunSpec:
    """One run: parameters (SI), the surface, as a canonical ``[surface]`` table, and the maps.

    ``surface`` accepts anything :func:`springblock.surface.canonical` does (a pattern string such
    as ``"square_pillars:n=4"`` or a table) and is stored in canonical form, so that two specs
    of the same run have the same key. ``maps`` (a :class:`~springblock.model.maps.Maps` or a
    ``[maps]`` table) enter the key by their fingerprint (files and arrays by the hash of their
    content); a run without maps keeps the key it had before maps existed.
    """

    params: Parameters
    surface: Any = field(default_factory=lambda: {"pattern": "smooth"})
    label: str = ""
    maps: Maps = field(default_factory=Maps)

    def __post_init__(self) -> None:
        object.__setattr__(self, "surface", _surface.canonical(self.surface))
        object.__setattr__(self, "maps", Maps.from_table(self.maps))

    def resolved(self) -> dict[str, Any]:
        """The fully resolved configuration: every parameter (SI) and the canonical surface. A
        mask or map file enters through the hash of its content, not its path: editing the file
        changes the key, and the same file in another folder (a study resumed elsewhere) is the
        same run."""
        surf = _by_content(self.surface)  # a hierarchical surface's levels too
        params = {k: _jsonable(v) for k, v in self.params.to_dict().items()}
        for k, default in ADDED_PARAMETERS.items():
            if params.get(k) == default:  # keys of runs made before the parameter existed stay valid
                del params[k]
        out = {"params": params, "surface": surf}
        if self.maps:  # runs without maps keep the keys of the runs made before maps existed
            out["maps"] = _by_content(self.maps.fingerprint())
        return out

    def key(self) -> str:
        """16 hex digits identifying the run (SHA-256 of the resolved configuration)."""
        text = json.dumps(self.resolved(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    def with_seed(self, seed: int) -> RunSpec:
        """The same run with another seed of the random friction coefficients."""
        return RunSpec(self.params.replace(seed=int(seed)), self.surface, self.label, self.maps)

    def contact(self) -> np.ndarray:
        """The contact mask of this run's mesh."""
        return _surface.from_spec(self.surface, self.params.nx, self.params.ny)


# Parameters added after the run cache's keys were first defined, with the default that does what
# every run did before they existed: they enter a key only when set to something else.
ADDED_PARAMETERS = {"quiet_step": 1, "quiet_margin": 1e-3, "quiet_settle": 1.0, "neighbour_pull": False}


def _jsonable(v):
    return list(v) if isinstance(v, tuple) else v


def _by_content(spec: Any) -> Any:
    """``spec`` (a surface table, a maps fingerprint) with every ``file`` path replaced by the
    SHA-256 of the file's content (kept where the fingerprint already holds it)."""
    if isinstance(spec, list):
        return [_by_content(v) if isinstance(v, dict) else v for v in spec]
    if not isinstance(spec, dict):
        return spec
    out = {k: _by_content(v) for k, v in spec.items() if k != "file"}
    if "file" in spec and "file_sha256" not in out:
        out["file_sha256"] = _file_hash(spec["file"])
    return out


def _file_hash(path) -> str:
    try:
        return hashlib.sha256(Path(path).read_bytes()).hexdigest()
    except OSError:
        return "unreadable"


def execute(spec: RunSpec, *, threads: int | None = None, progress: bool = False):
    """Run ``spec`` and return its Result, with the run key and surface in its attributes."""
    from springblock.engine.run import simulate

    contact = spec.contact()
    result = simulate(spec.params, contact, maps=spec.maps, threads=threads, progress=progress)
    result.attrs.update(
        {
            "run_key": spec.key(),
            "surface": json.dumps(spec.surface, sort_keys=True),
            "surface_description": _surface.describe(spec.surface),
            "label": spec.label,
        }
    )
    return result


def compile_kernels(
    params: Parameters | None = None, parallel: bool = False, mapped: bool = False
) -> float | None:
    """Compile the kernels that a run of ``params`` (default: the paper's) uses, or load them from
    Numba's disk cache, by one step of a 2 x 2 mesh with the same types of values (``mapped``:
    those of a run with maps); return the seconds it took, None if these parameters do not allow
    the small run (the run then compiles them itself). A run's wall time (and the throughput
    printed from it) then excludes the compilation, some 30 s after installation."""
    from springblock.engine.run import Run

    params = params or Parameters()
    t0 = time.perf_counter()
    try:
        tiny = params.replace(
            nx=2, ny=2, duration=params.time_step, sample_interval=params.time_step, snapshot_times=()
        )
    except SpringblockError:
        return None
    # any map (here a uniform one) gives a run the kernels of a run with maps
    maps = Maps(mu_s_sd=float(tiny.mu_s_sd)) if mapped else None
    Run(tiny, maps=maps, parallel=parallel).advance(1)
    return time.perf_counter() - t0


def realisation_seeds(base_seed: int, realisations: int) -> list[int]:
    """Seeds of ``realisations`` independent realisations, all reproducible from ``base_seed``.

    NumPy's SeedSequence spawns statistically independent children: seed r is child r of
    ``base_seed``, so adding realisations keeps the earlier ones.
    """
    if realisations < 1:
        from springblock.errors import ConfigError

        raise ConfigError("realisations", f"must be an integer >= 1, got {realisations}")
    root = np.random.SeedSequence(int(base_seed))
    return [int(c.generate_state(1, np.uint64)[0] >> np.uint64(1)) for c in root.spawn(realisations)]
