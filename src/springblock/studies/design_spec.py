"""A design file: its ``[design]`` table read and checked into a :class:`DesignSpec` (the budget,
the sampler, the base configuration, the objectives and the space), and the measures an objective
takes from the ensembles of a trial.

A design file holds one table::

    [design]
    trials = 40                 # designs evaluated (duplicates and invalid points are free)
    realisations = 3            # per design, the same seeds for every design
    confirm_realisations = 10   # the best designs are run again with this many
    confirm_best = 3            # how many best designs (or designs of the Pareto front)
    sampler = "tpe"             # tpe (one objective), nsga2 (several), random, grid
    seed = 0                    # of the sampler; base_seed: of the realisations
    [design.base]               # a configuration as `springblock run` takes it ([maps] too), or its path
    mesh.n = 20
    [[design.objective]]
    measure = "mu_s"            # mu_s, mu_d, mu_ratio (mu_s / mu_d), anisotropy
    direction = "maximize"      # or minimize; or target = 0.6 (minimise |value - 0.6|)
    [design.space]              # springblock.studies.design_space
    "surface.n" = {int = [1, 8]}
    "maps.mu_s_mean" = {float = [0.5, 1.2]}     # springblock.studies.design_maps

An ``anisotropy`` objective is the largest over the smallest mean (mu_s)_M (``of = "mu_d"``: of
(mu_d)_M) over its ``angles`` (default ``[0, 90]``; :func:`springblock.studies.polar.anisotropy`);
every other measure is taken at the design's own sliding angle. The measures are the entries of
:data:`MEASURES`.
"""

from __future__ import annotations

import difflib
import hashlib
import json
import math
import tomllib
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from springblock.errors import ConfigError
from springblock.model import config as _cfg
from springblock.model.maps import Maps
from springblock.model.params import Parameters, flatten_config, read_int
from springblock.studies.design_space import DesignSpace, parse_space
from springblock.studies.ensemble import EnsembleResult
from springblock.studies.polar import anisotropy, parse_angles
from springblock.studies.stats import Stat, ratio
from springblock.studies.sweep_spec import read_base

__all__ = ["MEASURES", "SAMPLERS", "DesignSpec", "Measure", "Objective", "load_design", "parse_design"]

# The keys of [design].
DESIGN_KEYS = (
    "trials",
    "realisations",
    "confirm_realisations",
    "confirm_best",
    "sampler",
    "seed",
    "base_seed",
    "population",
    "description",
    "base",
    "objective",
    "space",
)
# The samplers: Optuna's TPE, NSGA-II, random and brute-force (every point of a discrete space once).
SAMPLERS = ("tpe", "nsga2", "random", "grid")
_DIRECTIONS = {"maximize": "maximize", "maximise": "maximize", "max": "maximize"} | {
    "minimize": "minimize",
    "minimise": "minimize",
    "min": "minimize",
}
_OBJECTIVE_KEYS = ("measure", "direction", "target", "angles", "of")


@dataclass(frozen=True)
class Objective:
    """One objective: a ``measure`` (a key of :data:`MEASURES`) to ``direction`` (``maximize`` or
    ``minimize``), or to bring close to ``target`` (then minimised: ``|value - target|``);
    ``angles`` [deg] and ``of`` (``mu_s`` or ``mu_d``) for an anisotropy."""

    measure: str
    direction: str = "maximize"
    target: float | None = None
    angles: tuple[float, ...] = ()
    of: str = "mu_s"

    @property
    def label(self) -> str:
        """The name of its columns: ``mu_s``, ``mu_d``, ``mu_ratio``, ``anisotropy_mu_s``."""
        return f"anisotropy_{self.of}" if self.measure == "anisotropy" else self.measure

    @property
    def study_direction(self) -> str:
        """The direction Optuna optimises the objective value in."""
        return "minimize" if self.target is not None else self.direction

    def value(self, measured: float) -> float:
        """The objective value of a measured value: itself, or its distance to the target."""
        return measured if self.target is None else abs(measured - self.target)

    @property
    def short(self) -> str:
        """``mu_s (max)``, ``mu_ratio (target 1.5)``: the label and the goal, for axes."""
        goal = f"target {self.target:g}" if self.target is not None else self.direction[:3]
        return f"{self.label} ({goal})"

    def describe(self) -> str:
        """``maximise (mu_s)_M``, ``(mu_s)_M / (mu_d)_M close to 1.5``."""
        what = MEASURES[self.measure].text.format(of=_TEXT[self.of], angles=_angles(self.angles))
        if self.target is not None:
            return f"{what} close to {self.target:g}"
        return f"{'maximise' if self.direction == 'maximize' else 'minimise'} {what}"


_TEXT = {"mu_s": "(mu_s)_M", "mu_d": "(mu_d)_M"}


def _angles(angles: tuple[float, ...]) -> str:
    return ", ".join(f"{a:g}" for a in angles) + " deg"


@dataclass(frozen=True)
class Measure:
    """A measure of a trial: its text (``{of}`` and ``{angles}`` filled in), whether it has its own
    sliding angles, and ``compute(objective, ensembles by angle, design angle) -> (value, sem,
    reason)``: NaN and the reason where the ensembles do not define it."""

    text: str
    has_angles: bool
    compute: Callable[[Objective, dict[float, EnsembleResult], float], tuple[float, float, str]]


def _reason(stats: list[Stat]) -> str:
    for s in stats:
        if s.excluded:
            return s.excluded[0][1]
    return "undefined"


def _stat(which: str) -> Callable[[Objective, dict[float, EnsembleResult], float], tuple[float, float, str]]:
    def compute(_obj: Objective, ens: dict[float, EnsembleResult], angle: float):
        s = ens[angle].stat(which)
        return (s.mean, s.sem, "") if s.n else (math.nan, math.nan, _reason([s]))

    return compute


def _mu_ratio(_obj: Objective, ens: dict[float, EnsembleResult], angle: float):
    e = ens[angle]
    r = ratio(e.mu_s, e.mu_d)
    return (r.value, r.sem, "") if math.isfinite(r.value) else (math.nan, math.nan, _reason([e.mu_s, e.mu_d]))


def _anisotropy(obj: Objective, ens: dict[float, EnsembleResult], _angle: float):
    stats = [ens[a].stat(obj.of) for a in obj.angles]
    a = anisotropy(obj.angles, stats)
    if math.isnan(a.value):
        return math.nan, math.nan, f"fewer than two angles define {_TEXT[obj.of]}: {_reason(stats)}"
    return a.value, a.sem, ""


# The measures an objective may take, by name. A new one is one entry: its text, whether it runs
# at angles of its own, and how it is computed from the ensembles of a trial.
MEASURES: dict[str, Measure] = {
    "mu_s": Measure("(mu_s)_M", False, _stat("mu_s")),
    "mu_d": Measure("(mu_d)_M", False, _stat("mu_d")),
    "mu_ratio": Measure("(mu_s)_M / (mu_d)_M", False, _mu_ratio),
    "anisotropy": Measure("the anisotropy max / min of {of} over {angles}", True, _anisotropy),
}


@dataclass
class DesignSpec:
    """A design file read and checked. ``space`` is the search space over the base configuration,
    ``objectives`` what is optimised (several: a Pareto front), ``trials`` the number of designs
    evaluated, each with ``realisations`` (seeds from ``base_seed``, the same for every design);
    the ``confirm_best`` best designs are run again with ``confirm_realisations``. ``sampler``
    is one of :data:`SAMPLERS`, ``seed`` its seed, ``population`` the NSGA-II population."""

    space: DesignSpace
    objectives: tuple[Objective, ...]
    trials: int = 20
    realisations: int = 3
    confirm_realisations: int = 10
    confirm_best: int = 3
    sampler: str = "tpe"
    seed: int = 0
    base_seed: int = 0
    population: int = 20
    description: str = ""
    text: str = ""
    source: str = "design"

    @property
    def directions(self) -> list[str]:
        """Optuna's direction of every objective value."""
        return [o.study_direction for o in self.objectives]

    def angles(self, design_angle: float) -> tuple[float, ...]:
        """The sliding angles [deg] a trial runs: the design's (for the measures taken there) and
        those of its anisotropies, each once."""
        out: list[float] = []
        for o in self.objectives:
            for a in o.angles if MEASURES[o.measure].has_angles else (design_angle,):
                if float(a) not in out:
                    out.append(float(a))
        return tuple(out)

    def study_id(self) -> str:
        """The identity of the search (a hash of the space, base, objectives, realisations, seeds
        and sampler): a study folder holds one. The budget and the confirmation may change."""
        what = {
            "space": [asdict(d) for d in self.space.dims],
            "base": self.space.base_flat,
            "surface": self.space.base_surface,
            "objectives": [asdict(o) for o in self.objectives],
            "realisations": self.realisations,
            "base_seed": self.base_seed,
            "sampler": [self.sampler, self.seed, self.population],
        }
        space = self.space
        if space.base_maps or space.map_templates:  # a search without maps keeps its identity
            what["maps"] = {"base": space.base_maps.fingerprint(), "space": list(space.map_templates)}
        text = json.dumps(what, sort_keys=True, default=str)
        return hashlib.sha256(text.encode()).hexdigest()[:16]


def load_design(path: str | Path) -> DesignSpec:
    """Read and check the design file at ``path``; every error is a ConfigError naming the key."""
    path = Path(path)
    try:
        text = path.read_bytes().decode("utf-8")
    except FileNotFoundError:
        raise ConfigError(str(path), "design file not found") from None
    except IsADirectoryError:
        raise ConfigError(str(path), "is a directory, expected a TOML design file") from None
    except UnicodeDecodeError:
        raise ConfigError(str(path), "not a UTF-8 text file, expected a TOML design file") from None
    except OSError as exc:
        raise ConfigError(str(path), f"cannot read the design file ({exc.strerror or exc})") from None
    try:
        mapping = tomllib.loads(text)
    except ValueError as exc:
        raise ConfigError(str(path), f"not valid TOML ({exc})") from None
    spec = parse_design(mapping, base_dir=path.parent, source=str(path))
    spec.text = text
    return spec


def _suggest(name: str, choices) -> str:
    close = difflib.get_close_matches(name, list(choices), n=1)
    return f" (did you mean '{close[0]}'?)" if close else ""


def _int(key: str, value: Any, low: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < low:
        raise ConfigError(key, f"must be an integer >= {low}, got {value!r}")
    return value


def parse_design(mapping: Any, base_dir: str | Path | None = None, source: str = "design") -> DesignSpec:
    """The :class:`DesignSpec` of a mapping as read from a design file (see the module docstring)."""
    base_dir = Path.cwd() if base_dir is None else Path(base_dir)
    if not isinstance(mapping, dict) or "design" not in mapping:
        raise ConfigError(source, "a design file holds a [design] table (with [design.space] and objectives)")
    for name in mapping:
        if name != "design":
            raise ConfigError(name, "unknown table; a design file holds one [design] table")
    d = mapping["design"]
    if not isinstance(d, dict):
        raise ConfigError("design", f"expected a table, got {d!r}")
    for name in d:
        if name not in DESIGN_KEYS:
            raise ConfigError(
                f"design.{name}",
                f"unknown key; allowed: {', '.join(DESIGN_KEYS)}" + _suggest(name, DESIGN_KEYS),
            )
    trials = _int("design.trials", d.get("trials", 20), 1)
    realisations = _int("design.realisations", d.get("realisations", 3), 1)
    confirm = _int("design.confirm_realisations", d.get("confirm_realisations", max(10, realisations)), 1)
    if confirm < realisations:
        raise ConfigError(
            "design.confirm_realisations",
            f"must be at least realisations = {realisations} (the best designs are run again with more)",
        )
    confirm_best = _int("design.confirm_best", d.get("confirm_best", 3), 1)
    seed = _int("design.seed", d.get("seed", 0), 0)
    population = _int("design.population", d.get("population", 20), 2)
    description = d.get("description", "")
    if not isinstance(description, str):
        raise ConfigError("design.description", f"expected a string, got {description!r}")

    base = d.get("base", _cfg.DEFAULT_CONFIG)
    try:
        base, base_dir_of_base = read_base(base, base_dir)
    except ConfigError as exc:
        raise ConfigError(f"design.{exc.key}", exc.message) from None
    try:
        base_flat = flatten_config({k: v for k, v in base.items() if k not in ("surface", "maps")})
        base_surface = _cfg.surface_table(base.get("surface"), base_dir_of_base)
        base_maps = Maps.from_table(base.get("maps"), base_dir_of_base)
        base_surface.setdefault("pattern", "smooth")
        Parameters.from_flat(base_flat)
    except ConfigError as exc:
        raise ConfigError(f"design.base.{exc.key}", exc.message) from None
    base_seed = d.get("base_seed")
    if base_seed is None:
        base_seed = read_int("seed", base_flat.get("seed", Parameters.seed))
    if isinstance(base_seed, bool) or not isinstance(base_seed, int) or not 0 <= base_seed < 2**63:
        raise ConfigError("design.base_seed", f"must be an integer in [0, 2^63), got {base_seed!r}")

    objectives = _read_objectives(d.get("objective"))
    space = parse_space(d.get("space"), base_flat, base_surface, base_dir, "design.space", base_maps)
    sampler = d.get("sampler", "tpe" if len(objectives) == 1 else "nsga2")
    if sampler not in SAMPLERS:
        raise ConfigError("design.sampler", f"must be one of {', '.join(SAMPLERS)}, got {sampler!r}")
    if sampler == "grid" and space.points() is None:
        raise ConfigError(
            "design.sampler",
            "grid tries every point of a discrete space: give every float range a step (and at "
            "most 100000 points), or use tpe, nsga2 or random",
        )
    return DesignSpec(
        space=space,
        objectives=objectives,
        trials=trials,
        realisations=realisations,
        confirm_realisations=confirm,
        confirm_best=confirm_best,
        sampler=sampler,
        seed=seed,
        base_seed=int(base_seed),
        population=population,
        description=description,
        source=source,
    )


def _read_objectives(raw: Any) -> tuple[Objective, ...]:
    if raw is None:
        raise ConfigError(
            "design.objective", 'missing: give [[design.objective]] with measure = "mu_s" and direction'
        )
    tables = [raw] if isinstance(raw, dict) else raw
    if not isinstance(tables, list) or not tables or not all(isinstance(t, dict) for t in tables):
        raise ConfigError("design.objective", "expected [[design.objective]] tables, one per objective")
    out = []
    for n, t in enumerate(tables, 1):
        where = "design.objective" if len(tables) == 1 else f"design.objective[{n}]"
        out.append(_read_objective(t, where))
    labels = [o.label for o in out]
    for label in labels:
        if labels.count(label) > 1:
            raise ConfigError("design.objective", f"the measure {label} is given twice; give each once")
    return tuple(out)


def _read_objective(t: dict[str, Any], where: str) -> Objective:
    for k in t:
        if k not in _OBJECTIVE_KEYS:
            raise ConfigError(
                f"{where}.{k}",
                f"unknown key; allowed: {', '.join(_OBJECTIVE_KEYS)}" + _suggest(k, _OBJECTIVE_KEYS),
            )
    measure = t.get("measure")
    if measure not in MEASURES:
        hint = " (give target = value with the measure it applies to)" if measure == "target" else ""
        raise ConfigError(f"{where}.measure", f"must be one of {', '.join(MEASURES)}, got {measure!r}{hint}")
    if ("direction" in t) == ("target" in t):
        raise ConfigError(where, 'give either direction = "maximize" or "minimize", or target = a value')
    direction = "minimize"
    if "direction" in t:
        direction = _DIRECTIONS.get(str(t["direction"]).lower(), "")
        if not direction:
            raise ConfigError(f"{where}.direction", f"must be maximize or minimize, got {t['direction']!r}")
    target = t.get("target")
    if target is not None and (
        isinstance(target, bool) or not isinstance(target, (int, float)) or not math.isfinite(target)
    ):
        raise ConfigError(f"{where}.target", f"expected a number, got {target!r}")
    has_angles = MEASURES[measure].has_angles
    if not has_angles and ("angles" in t or "of" in t):
        key = "angles" if "angles" in t else "of"
        raise ConfigError(f"{where}.{key}", f"belongs to an anisotropy, not to {measure}")
    angles: tuple[float, ...] = ()
    of = t.get("of", "mu_s")
    if has_angles:
        try:
            angles = parse_angles(t.get("angles", [0, 90]))
        except ConfigError as exc:
            raise ConfigError(f"{where}.angles", exc.message) from None
        if len(angles) < 2:
            raise ConfigError(f"{where}.angles", f"an anisotropy needs at least two directions, got {angles}")
        if of not in _TEXT:
            raise ConfigError(f"{where}.of", f"must be mu_s or mu_d, got {of!r}")
    return Objective(measure, direction, None if target is None else float(target), angles, of)
