"""Material maps in a design space: the ``maps.<name>`` keys, a list of maps or a family of them.

A key ``maps.<name>`` (``name`` one of :data:`~springblock.model.maps.MAP_NAMES`) gives the map of
that parameter (``model/maps.py``, docs/howto/maps.md) at every point of the space, on top of the
base's ``[maps]``::

    [design.space]
    "maps.density" = ["2000 kg/m^3", {gradient = "x", range = [1000, 3000]}]    # these maps
    "maps.mu_s_mean" = {float = [0.5, 1.2]}                                    # a constant in a range
    "maps.youngs_modulus" = {regions = {contact = {float = [1, 20], unit = "MPa"}, free = "10 MPa"}}

A list is a choice among maps (constants, with their unit, or tables of any form). Any other value
is a *family*: a map written in one of its forms whose values may themselves be ranges or choices
of :data:`~springblock.studies.design_kinds.PARAMETER_KINDS` (``{float = [1, 20], unit = "MPa"}``,
``{int = [0, 10]}``, ``{choices = [...]}``). Each such *ranged leaf* is a dimension of the space of
its own, named by its place in the map (``maps.youngs_modulus.regions.contact``,
``maps.mu_s_mean.range.0``; the whole map, ``maps.mu_s_mean``, when the range is the map), suggested
to the sampler as any other dimension; a point's map is the family with the point's values put in
its leaves (:func:`fill`). A family without a ranged leaf is one map: a choice of one.

Leaves without a unit are in the SI unit of the map's parameter (a band's ``from`` and ``to`` in
blocks). A point's maps are checked as a run's are, against its mesh, surface and parameters
(``DesignSpace.resolve``): one that cannot be run is an invalid trial with its reason.
:func:`check_space_maps` refuses, when the file is read, a leaf whose end gives no valid map.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from springblock.errors import ConfigError
from springblock.model.maps import MAP_NAMES, Maps
from springblock.model.schema import suggest
from springblock.studies.design_kinds import PARAMETER_KINDS, Choices, Kind, read_kind

__all__ = ["MapChoices", "check_space_maps", "fill", "is_map_key", "read_map_key", "template_text"]


@dataclass(frozen=True)
class MapChoices(Choices):
    """A choice among maps: ``values`` are their labels, as Optuna stores them (a constant as
    written, a table as :func:`template_text` writes it), ``maps`` the maps themselves."""

    maps: tuple[Any, ...] = ()

    def value(self, raw: Any) -> Any:
        """The map of the label ``raw``, as the ``[maps]`` table of a configuration takes it."""
        return self.maps[list(self.values).index(raw)]

    def describe(self) -> str:
        """The maps in words: constants as given, tables in inline TOML."""
        shown = (v if isinstance(m, dict) else json.dumps(v) for v, m in zip(self.values, self.maps))
        return "one of " + ", ".join(shown)


@dataclass(frozen=True)
class _Leaf:
    """The place of a ranged leaf in a family: the name of its dimension."""

    name: str


def is_map_key(name: str) -> bool:
    """Whether the key ``name`` of a space is a map (``maps`` or ``maps.<...>``)."""
    return name == "maps" or name.startswith("maps.")


def read_map_key(
    name: str, value: Any, where: str, base_dir: Path
) -> tuple[str, Any, list[tuple[str, Kind]]]:
    """The key ``name`` (``maps.<map name>``) of a space with its ``value`` read: the map's name,
    its template (the family, leaves marked) and its dimensions ``(name, kind)``, the ranged
    leaves in the order written. Errors name the key ``where.name...``; files are taken relative
    to ``base_dir``."""
    key = f"{where}.{name}"
    parts = name.split(".")
    if len(parts) != 2 or not parts[1]:
        raise ConfigError(key, "expected maps.<name>, the map of one parameter: " + ", ".join(MAP_NAMES))
    map_name = parts[1]
    if map_name not in MAP_NAMES:
        raise ConfigError(
            key, "no map of this name; allowed: " + ", ".join(MAP_NAMES) + suggest(map_name, MAP_NAMES)
        )
    if isinstance(value, list):
        return map_name, _Leaf(name), [(name, _read_choices(key, map_name, value, base_dir))]
    leaves: list[tuple[str, Kind]] = []
    template = _template(name, value, where, leaves)
    if not leaves:  # one map: a choice of one
        return map_name, _Leaf(name), [(name, _read_choices(key, map_name, [value], base_dir))]
    first = fill(template, {n: kind.value(kind.first()) for n, kind in leaves})
    _check_form(key, map_name, first, base_dir)
    return map_name, template, leaves


def _template(name: str, value: Any, where: str, leaves: list[tuple[str, Kind]]) -> Any:
    """``value`` with its ranged leaves replaced by their place (appended to ``leaves``)."""
    if isinstance(value, dict) and set(value) & set(PARAMETER_KINDS):
        leaves.append((name, read_kind(f"{where}.{name}", value)))
        return _Leaf(name)
    if isinstance(value, dict):
        return {k: _template(f"{name}.{k}", v, where, leaves) for k, v in value.items()}
    if isinstance(value, list):
        return [_template(f"{name}.{k}", v, where, leaves) for k, v in enumerate(value)]
    return value


def _read_choices(key: str, map_name: str, values: list[Any], base_dir: Path) -> MapChoices:
    if not values:
        raise ConfigError(key, "expected a non-empty list of maps (constants or map tables)")
    labels = []
    for k, v in enumerate(values):
        if isinstance(v, bool) or not isinstance(v, (str, int, float, dict)):
            raise ConfigError(f"{key}[{k}]", f"a map is a constant or a map table, got {v!r}")
        found: list[tuple[str, Kind]] = []
        _template("", v, key, found)
        if found:
            raise ConfigError(
                f"{key}[{k}]", "a choice is one map; a family (a map with ranges) is the key's whole value"
            )
        _check_form(f"{key}[{k}]", map_name, v, base_dir)
        labels.append(v if not isinstance(v, dict) else template_text(v))
    if len({json.dumps(x) for x in labels}) != len(labels):
        raise ConfigError(key, f"a map is given twice in {values!r}; give each once")
    return MapChoices(tuple(labels), maps=tuple(values))


def _check_form(key: str, map_name: str, spec: Any, base_dir: Path) -> None:
    """Refuse a map that is not one of the forms of a map (``model/maps.py``), naming ``key``."""
    try:
        Maps(base_dir=base_dir, **{map_name: spec})
    except ConfigError as exc:
        sub = exc.key.removeprefix(f"maps.{map_name}")
        raise ConfigError(key + sub, exc.message) from None


def fill(template: Any, values: dict[str, Any]) -> Any:
    """The map of a family ``template`` with ``values`` (dimension name -> the value as a
    configuration takes it) in its leaves."""
    if isinstance(template, _Leaf):
        return values[template.name]
    if isinstance(template, dict):
        return {k: fill(v, values) for k, v in template.items()}
    if isinstance(template, list):
        return [fill(v, values) for v in template]
    return template


def template_text(template: Any) -> str:
    """A map or a family as an inline TOML table, each ranged leaf as ``<its dimension>``."""
    if isinstance(template, _Leaf):
        return f"<{template.name}>"
    if isinstance(template, dict):
        return "{" + ", ".join(f"{k} = {template_text(v)}" for k, v in template.items()) + "}"
    if isinstance(template, list):
        return "[" + ", ".join(template_text(v) for v in template) + "]"
    return json.dumps(template)


def check_space_maps(space: Any, where: str) -> None:
    """Refuse the maps of a space (a ``DesignSpace``) that no point could run: the base's maps at
    the space's first and last points, and each ranged leaf at its two ends with the other
    dimensions at their first, then their last values. A leaf end (or the base) is refused when
    both points fail for their maps; a point that fails for its surface says nothing about them."""
    dims = [d for d in space.dims if d.role == "map"]
    if not dims and not space.base_maps:
        return
    ends: list[tuple[Any, Any]] = [(None, None)]
    ends += [(d, end) for d in dims for end in dict.fromkeys((d.kind.first(), d.kind.last()))]
    for dim, end in ends:
        chosen = {} if dim is None else {dim.name: end}
        errors = []
        for last in (False, True):
            try:
                space.resolve(space.first_point(chosen, last=last))
            except ConfigError as exc:
                errors.append(exc)
        if len(errors) < 2 or not all(e.key.startswith("maps.") for e in errors):
            continue
        err = errors[0]
        if dim is None:
            raise ConfigError(
                where,
                f"no point tried has valid maps ({err.key}: {err.message}); "
                "check [design.base.maps] and the maps.* keys",
            )
        raise ConfigError(
            f"{where}.{dim.name}", f"the value {end!r} gives no valid map: {err.key}: {err.message}"
        )
