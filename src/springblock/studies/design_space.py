"""The search space of an inverse design: what a ``[design.space]`` table declares, point by point.

Each entry of the table is one dimension of the space, a key of a run configuration and the values
it may take::

    [design.space]
    "surface.pattern" = ["square_pillars", "transversal_grooves"]   # a list: these values
    "surface.n" = {int = [1, 8]}                                     # integers 1 ... 8
    "load.sliding_angle" = {float = [0, 90], step = 15}              # 0, 15, ..., 90
    "load.pressure" = {float = [0.05, 0.2], unit = "MPa", log = true}

The kinds of value are the entries of
:data:`~springblock.studies.design_kinds.PARAMETER_KINDS` (``choices``, ``int``, ``float``;
:mod:`springblock.studies.design_kinds`); a new kind is one more entry there. The ranges of a
family of maps are these kinds too.

The keys are

``surface``
    a whole surface (choices of pattern strings, ``"square_pillars:n=20 > square_pillars:n=4"``);
``surface.pattern`` and ``surface.<key>``
    the pattern of level 1 and its keys (``n``, ``n_g``, ``n_px``, ...);
``surface.levels``
    the finer levels of a hierarchical surface as one string (``"square_pillars:n=2"``; ``""`` for
    none);
``surface.level<k>.pattern``, ``surface.level<k>.origin``, ``surface.level<k>.<key>``
    the pattern (``"none"``: no level k nor below), origin and keys of level k >= 2;
``maps.<name>``
    the map of a parameter (``youngs_modulus``, ``mu_s_mean``, ...): a list of maps, or a family
    of maps whose values are ranges, each range a dimension of its own
    (``maps.youngs_modulus.regions.contact``; :mod:`springblock.studies.design_maps`), on top of
    the base's ``[maps]``;
any other ``section.key`` or parameter name
    a parameter, as ``springblock run --set`` names it (``load.sliding_angle``, ``pressure``).

A surface key is *conditional*: it is suggested only at points whose pattern (chosen, or the
base's) takes that key, so ``surface.n_px`` is a dimension of rectangular pillars only; the
patterns are suggested first, then their keys (:meth:`DesignSpace.suggest`). A point is resolved
into a :class:`~springblock.studies.tasks.RunSpec` on top of the base configuration
(:meth:`DesignSpace.resolve`); a point that cannot be run (a size that does not fit the mesh, a
map out of its parameter's range) is a ConfigError there, which a search records as a failed
trial, not a crash.
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from springblock import surface as _surface
from springblock.errors import ConfigError
from springblock.model import config as _cfg
from springblock.model.map_values import check_maps
from springblock.model.maps import Maps
from springblock.model.params import SECTIONS, Parameters
from springblock.studies.design_kinds import MAX_POINTS, PARAMETER_KINDS, Choices, Kind, read_kind
from springblock.studies.design_maps import check_space_maps, fill, is_map_key, read_map_key, template_text
from springblock.studies.sweep_spec import column_name
from springblock.studies.tasks import RunSpec
from springblock.surface.hierarchy import MAX_LEVELS, ORIGINS
from springblock.surface.registry import RESERVED_KEYS, get
from springblock.surface.spec import LEVEL_SEPARATOR

__all__ = ["DesignSpace", "Dimension", "choice_table", "parse_space", "pattern_keys", "point_id"]

# Keys of a [surface] table that set the same thing: a key of the space drops the base's others.
_SURFACE_EXCLUSIVE = {"n": ("n_g", "n_p"), "n_g": ("n",), "n_p": ("n",)}
_LEVEL_KEY = re.compile(r"^surface\.level(\d+)\.(\w+)$")


# ----------------------------------------------------------------------------------------------
# Dimensions and the space
# ----------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Dimension:
    """One key of the space: its name as written in canonical form (``surface.n``,
    ``load.sliding_angle``, ``surface.level2.pattern``, ``maps.youngs_modulus.regions.contact``),
    its kind, its role (``surface``, ``pattern``, ``key``, ``levels``, ``origin``, ``param`` or
    ``map``), the surface level it belongs to (0 for a parameter or a map) and its key in that
    level's table, among the parameters, or the name of its map (``youngs_modulus``)."""

    name: str
    kind: Kind
    role: str
    level: int
    key: str

    @property
    def column(self) -> str:
        """The column of ``trials.csv``: the name, with the unit of a range that has one."""
        unit = getattr(self.kind, "unit", "")
        return f"{self.name} [{unit}]" if unit else self.name


def _rank(d: Dimension) -> int:
    """Patterns before their keys, coarse levels before fine ones, parameters and maps last."""
    role = {"surface": 0, "pattern": 1, "origin": 2, "key": 3, "levels": 4}
    return 1000 if d.role in ("param", "map") else 10 * d.level + role[d.role]


def point_id(point: dict[str, Any]) -> str:
    """The identity of a point (its values, in a canonical JSON form)."""
    return json.dumps(point, sort_keys=True, separators=(",", ":"))


@dataclass(frozen=True)
class DesignSpace:
    """The dimensions of a design space, in the order they are suggested, over a base configuration
    (flat parameters, a ``[surface]`` table and maps; relative files taken from ``base_dir``);
    ``map_templates`` holds the map of each ``maps.<name>`` key, ``(name, family)``, whose leaves
    the map dimensions fill in (:mod:`springblock.studies.design_maps`)."""

    dims: tuple[Dimension, ...]
    base_flat: dict[str, Any]
    base_surface: dict[str, Any]
    base_dir: Path
    base_maps: Maps = field(default_factory=Maps)
    map_templates: tuple[tuple[str, Any], ...] = ()

    # ----- which dimensions a point has -----
    def _pattern(self, level: int, point: dict[str, Any]) -> str | None:
        """The pattern of ``level`` at ``point`` (None: the surface has no such level)."""
        for k in range(2, level + 1):  # a level is there only if every level above it is
            if point.get(f"surface.level{k}.pattern") == "none":
                return None
        if level == 1:
            return str(point.get("surface.pattern", self.base_surface.get("pattern", "smooth")))
        chosen = point.get(f"surface.level{level}.pattern")
        if chosen is not None:
            return str(chosen)
        base = self._base_level(level)
        return None if base is None else str(base.get("pattern", "smooth"))

    def _base_level(self, level: int) -> dict[str, Any] | None:
        if level == 1:
            return {k: v for k, v in self.base_surface.items() if k != "levels"}
        levels = self.base_surface.get("levels") or []
        return dict(levels[level - 2]) if len(levels) >= level - 1 else None

    def active(self, dim: Dimension, point: dict[str, Any]) -> bool:
        """Whether ``dim`` is a dimension of ``point`` (which holds the dimensions before it)."""
        if dim.role in ("surface", "levels", "param", "map") or (dim.role == "pattern" and dim.level <= 2):
            return True
        if dim.role == "pattern":
            return self._pattern(dim.level - 1, point) is not None
        pattern = self._pattern(dim.level, point)
        if pattern is None:
            return False
        return dim.role == "origin" or dim.key in pattern_keys(pattern)

    def suggest(self, trial) -> dict[str, Any]:
        """A point suggested by an Optuna ``trial``, define-by-run: patterns first, then the keys
        their patterns take, then the parameters."""
        point: dict[str, Any] = {}
        for dim in self.dims:
            if self.active(dim, point):
                point[dim.name] = dim.kind.suggest(trial, dim.name)
        return point

    def points(self, limit: int = MAX_POINTS) -> list[dict[str, Any]] | None:
        """Every point of a discrete space (conditional keys only where they apply), in order;
        None when a dimension is continuous or there are more than ``limit`` points."""
        grids = [d.kind.grid() for d in self.dims]
        if any(g is None for g in grids):
            return None
        out: list[dict[str, Any]] = []

        def walk(i: int, point: dict[str, Any]) -> None:
            if len(out) > limit:
                return
            if i == len(self.dims):
                out.append(dict(point))
                return
            dim = self.dims[i]
            if not self.active(dim, point):
                walk(i + 1, point)
                return
            for v in grids[i] or ():
                point[dim.name] = v
                walk(i + 1, point)
                del point[dim.name]

        walk(0, {})
        return None if len(out) > limit else out

    def normalise(self, params: dict[str, Any]) -> dict[str, Any]:
        """The point of parameters as Optuna stores them (a stepped float rounded as
        :meth:`suggest` gives it), in the order of the dimensions."""
        out = {}
        for dim in self.dims:
            if dim.name in params:
                out[dim.name] = dim.kind.normal(params[dim.name])
        return out

    def first_point(self, chosen: dict[str, Any] | None = None, last: bool = False) -> dict[str, Any]:
        """The point of the first (or ``last``) value of every dimension, with the values of
        ``chosen`` (dimension name -> value) instead."""
        chosen = chosen or {}
        point: dict[str, Any] = {}
        for dim in self.dims:
            if self.active(dim, point):
                end = dim.kind.last() if last else dim.kind.first()
                point[dim.name] = chosen.get(dim.name, end)
        return point

    # ----- a point as a run -----
    def surface_of(self, point: dict[str, Any]) -> dict[str, Any]:
        """The ``[surface]`` table of ``point``, on top of the base's."""
        if "surface" in point:
            return _cfg.surface_table(point["surface"], self.base_dir)
        table = self._table(1, point)
        if "surface.levels" in point:
            text = str(point["surface.levels"]).strip()
            parts = [] if text in ("", "none") else text.split(LEVEL_SEPARATOR)
            levels = [_surface.parse_level(part, k) for k, part in enumerate(parts, 2)]
        else:
            levels = []
            while self._pattern(len(levels) + 2, point) is not None:
                levels.append(self._table(len(levels) + 2, point))
        if levels:
            table["levels"] = levels
        return table

    def _table(self, level: int, point: dict[str, Any]) -> dict[str, Any]:
        prefix = "surface." if level == 1 else f"surface.level{level}."
        base = self._base_level(level)
        chosen = point.get(prefix + "pattern")
        if base is not None and (chosen is None or base.get("pattern") == chosen):
            table = base
        else:
            table = choice_table(str(chosen))
        for dim in self.dims:
            if dim.level == level and dim.role in ("key", "origin") and dim.name in point:
                for other in _SURFACE_EXCLUSIVE.get(dim.key, ()):
                    table.pop(other, None)
                table[dim.key] = dim.kind.value(point[dim.name])
        return table

    def maps_of(self, point: dict[str, Any]) -> Maps:
        """The maps of ``point``: the base's, with the map of each ``maps.<name>`` key (its family
        with the point's values) instead; a ConfigError if one is not a map."""
        values = {d.name: d.kind.value(point[d.name]) for d in self.dims if d.role == "map"}
        given = self.base_maps.given()
        for name, template in self.map_templates:
            given[name] = fill(template, values)
        return Maps(base_dir=self.base_dir, **given)

    def resolve(self, point: dict[str, Any], seed: int | None = None) -> RunSpec:
        """The run of ``point``: the base configuration with the point's values (and ``seed``);
        a ConfigError if it cannot be made (a bad value, a size that does not fit the mesh, a map
        of the wrong shape or out of its parameter's range on this mesh and surface)."""
        flat = dict(self.base_flat)
        for dim in self.dims:
            if dim.role == "param" and dim.name in point:
                _cfg.set_key(flat, dim.key, dim.kind.value(point[dim.name]))
        if seed is not None:
            _cfg.set_key(flat, "seed", int(seed))
        spec = RunSpec(Parameters.from_flat(flat), self.surface_of(point), maps=self.maps_of(point))
        contact = spec.contact()  # the sizes against the mesh
        if spec.maps:  # as a run checks them, before anything runs
            check_maps(spec.params, spec.maps.resolve(spec.params.nx, spec.params.ny, contact))
        return spec

    def describe(self) -> list[str]:
        """One line per dimension, then one per family of maps."""
        lines = [f"{d.name}: {d.kind.describe()}" for d in self.dims]
        for name, template in self.map_templates:
            if isinstance(template, dict):
                lines.append(f"maps.{name} = {template_text(template)}")
        return lines


# ----------------------------------------------------------------------------------------------
# Reading [design.space]
# ----------------------------------------------------------------------------------------------


def choice_table(choice: str) -> dict[str, Any]:
    """The table of a pattern chosen by name (``square_pillars``, or ``s6_10_4`` with its values)."""
    try:
        get(choice)
        return {"pattern": choice}
    except KeyError:
        return _surface.canonical({"pattern": choice})


def pattern_keys(choice: str) -> tuple[str, ...]:
    """The keys the pattern ``choice`` (a name or a name with values) takes."""
    if choice == "none":
        return ()
    try:
        return tuple(get(choice).keys)
    except KeyError:
        return tuple(get(_surface.canonical({"pattern": choice})["pattern"]).keys)


def _flatten(table: dict[str, Any], prefix: str = "") -> list[tuple[str, Any]]:
    """``(dotted key, value)`` for the entries of the table, TOML's nested tables (``surface.n``
    unquoted, ``[design.space.load]``, ``surface.level2.n``) read as dotted keys: a table under
    a section name, or under ``surface`` named ``level<k>``, is a table of keys; any other
    table is the kind of a key (``{int = [1, 8]}``)."""
    out = []
    for raw, value in table.items():
        name = f"{prefix}.{raw}" if prefix else str(raw)
        nested = (not prefix and raw in SECTIONS) or (prefix == "surface" and re.fullmatch(r"level\d+", raw))
        if isinstance(value, dict) and nested and not set(value) & set(PARAMETER_KINDS):
            out += _flatten(value, name)
        else:
            out.append((name, value))
    return out


def _dimension(name: str, value: Any, where: str) -> Dimension:
    key = f"{where}.{name}"
    kind = read_kind(key, value)
    strings = isinstance(kind, Choices) and all(isinstance(v, str) for v in kind.values)
    m = _LEVEL_KEY.match(name)
    if name == "surface" or m or (name.startswith("surface.") and name.count(".") == 1):
        level, sub = (int(m.group(1)), m.group(2)) if m else (1, name.partition(".")[2])
        if m and not 2 <= level <= MAX_LEVELS:
            raise ConfigError(key, f"the level must be in [2, {MAX_LEVELS}] (level 1 is surface.*)")
        role = {"": "surface", "pattern": "pattern", "levels": "levels", "origin": "origin"}.get(sub, "key")
        if role in ("surface", "pattern", "levels", "origin") and not strings:
            raise ConfigError(key, f"expected a list of strings, got {value!r}")
        if role == "pattern":
            for choice in kind.values:  # type: ignore[union-attr]
                if choice == "none" and level >= 2:
                    continue
                try:
                    pattern_keys(choice)
                except (KeyError, ConfigError):
                    raise ConfigError(
                        key, f"unknown pattern {choice!r}; allowed: {_surface.pattern_list()}"
                    ) from None
        if role == "origin":
            if level == 1:
                raise ConfigError(
                    key, "level 1 starts at the mesh's corner; an origin belongs to a level >= 2"
                )
            for choice in kind.values:  # type: ignore[union-attr]
                if choice not in ORIGINS:
                    raise ConfigError(key, f"an origin is one of {', '.join(ORIGINS)}, got {choice!r}")
        if role == "key" and (sub in RESERVED_KEYS or sub not in _surface.spec_keys()):
            raise ConfigError(
                key, "no pattern takes this key; a pattern's keys: springblock surface show --help"
            )
        return Dimension(name, kind, role, level, sub)
    if name.startswith("surface."):
        raise ConfigError(
            key, "expected surface.pattern, surface.<key>, surface.levels or surface.level<k>.<key>"
        )
    column = column_name(name, f"[{where}]")
    if column == "run.seed":
        raise ConfigError(key, "the realisations set the seeds; give design.base_seed instead")
    return Dimension(column, kind, "param", 0, column.split(".", 1)[1])


def parse_space(
    table: Any,
    base_flat: dict[str, Any],
    base_surface: dict[str, Any],
    base_dir: Path,
    where: str,
    base_maps: Maps | None = None,
) -> DesignSpace:
    """The space of ``table`` (a ``[design.space]`` mapping) over the base configuration (and its
    maps), every key, kind and range checked; every pattern it may choose must be buildable from
    the space's first values and the base, and every map valid at some point tried (a
    ConfigError names the key otherwise)."""
    if not isinstance(table, dict) or not table:
        raise ConfigError(where, 'expected a table of the keys to search, e.g. "surface.n" = {int = [1, 8]}')
    dims: list[Dimension] = []
    templates = []
    for name, value in _flatten(table):
        if is_map_key(name):
            map_name, template, leaves = read_map_key(name, value, where, base_dir)
            templates.append((map_name, template))
            dims += [Dimension(n, kind, "map", 0, map_name) for n, kind in leaves]
        else:
            dims.append(_dimension(name, value, where))
    map_names = [m for m, _ in templates]
    for m in map_names:
        if map_names.count(m) > 1:
            raise ConfigError(f"{where}.maps.{m}", "given twice; give each map once")
    names = [d.name for d in dims]
    if len(set(names)) != len(names):
        twice = next(n for n in names if names.count(n) > 1)
        raise ConfigError(f"{where}.{twice}", "given twice; give each key once")
    if "surface" in names and any(n.startswith("surface.") for n in names):
        raise ConfigError(
            f"{where}.surface", "a whole surface excludes surface.* keys; give one or the other"
        )
    if "surface.levels" in names and any(_LEVEL_KEY.match(n) for n in names):
        raise ConfigError(
            f"{where}.surface.levels", "excludes surface.level<k>.* keys; give one or the other"
        )
    for a, b in (("mesh.n", "mesh.nx"), ("mesh.n", "mesh.ny"), ("damping.damping", "damping.damping_ratio")):
        if a in names and b in names:
            raise ConfigError(f"{where}.{b}", f"conflicts with {a}: they set the same parameter; give one")
    dims.sort(key=_rank)  # stable: the order written within a rank
    space = DesignSpace(
        tuple(dims), dict(base_flat), dict(base_surface), base_dir, base_maps or Maps(), tuple(templates)
    )
    _check(space, where)
    check_space_maps(space, where)
    return space


def _check(space: DesignSpace, where: str) -> None:
    """Refuse what no point of the space could run: a surface key that no pattern of its level takes,
    a pattern whose required keys neither the space nor the base gives, a parameter value out of range."""
    by_name = {d.name: d for d in space.dims}
    for dim in space.dims:
        if dim.role == "key":
            prefix = "surface." if dim.level == 1 else f"surface.level{dim.level}."
            pdim = by_name.get(prefix + "pattern")
            base = space._pattern(dim.level, {})
            choices = list(pdim.kind.grid() or ()) if pdim else ([base] if base else [])
            if not any(dim.key in pattern_keys(str(c)) for c in choices):
                raise ConfigError(
                    f"{where}.{dim.name}",
                    f"no pattern of level {dim.level} in the space or the base takes the key "
                    f"{dim.key!r} (patterns: {', '.join(map(str, choices)) or 'none'})",
                )
        if dim.role == "param":
            grid = dim.kind.grid()
            if isinstance(dim.kind, Choices) or (grid is not None and len(grid) <= 50):
                values = list(grid or ())
            else:  # the two ends of a range
                values = [dim.kind.low, dim.kind.high]
            for v in values:
                flat = dict(space.base_flat)
                try:
                    _cfg.set_key(flat, dim.key, dim.kind.value(v))
                    Parameters.from_flat(flat)
                except ConfigError as exc:
                    raise ConfigError(f"{where}.{dim.name}", f"the value {v!r}: {exc.message}") from None
    for dim in space.dims:  # once every key is known to belong to some pattern
        if dim.role == "pattern":
            for choice in dim.kind.grid() or ():
                _check_pattern(space, where, dim.name, choice)
    _check_pattern(space, where, "", None)


def _check_pattern(space: DesignSpace, where: str, name: str, choice: Any) -> None:
    """Refuse a pattern choice (None: the space) of which no point tried has a valid surface: every
    point of a discrete space (up to 2000), else the first and the last values of every dimension."""
    chosen = {name: choice} if name else {}
    points = space.points(limit=2000)
    if points is None:
        points = [space.first_point(chosen), space.first_point(chosen, last=True)]
    points = [p for p in points if not name or p.get(name) == choice] or [space.first_point(chosen)]
    first: tuple[dict[str, Any], ConfigError] | None = None
    for point in points:
        try:
            _surface.canonical(space.surface_of(point))
            return
        except ConfigError as exc:
            first = first or (point, exc)
    assert first is not None
    bad, err = first
    raise ConfigError(
        f"{where}.{name}" if name else where,
        f"no point tried has a valid surface, e.g. {point_id(bad)} ({err.key}: {err.message}); "
        "give the pattern's keys in the space or in [design.base.surface]",
    )
