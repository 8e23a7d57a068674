"""The kinds of value a dimension of a design space takes: a list of choices, integers, numbers.

Each kind is a small frozen record with ``suggest(trial, name)`` (Optuna's define-by-run
suggestion), ``grid()`` (every value of a discrete dimension, None for a continuous one),
``first()``, ``last()``, ``normal(raw)`` (a value as Optuna stores it, as ``suggest`` gives
it), ``value(raw)`` (as a run configuration takes it, with its unit) and ``describe()``.
:data:`PARAMETER_KINDS` maps the key that introduces a kind in a ``[design.space]`` table
(``{int = [1, 8]}``) to its reader; a new kind is one more reader and one more entry (the ranges
of a family of material maps are these kinds too: :mod:`springblock.studies.design_maps`).
:func:`read_kind` reads one entry.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from springblock.errors import ConfigError

__all__ = ["MAX_POINTS", "PARAMETER_KINDS", "Choices", "FloatRange", "IntRange", "Kind", "read_kind"]

# A discrete dimension or space of more points than this is searched but not enumerated.
MAX_POINTS = 100_000
_VALUE = (str, int, float, bool)


@dataclass(frozen=True)
class Choices:
    """A list of values (strings, numbers, booleans), suggested as a categorical parameter."""

    values: tuple[Any, ...]

    def suggest(self, trial, name: str) -> Any:
        """Optuna's suggestion of one of the values."""
        return trial.suggest_categorical(name, list(self.values))

    def grid(self) -> list[Any]:
        """Every value."""
        return list(self.values)

    def first(self) -> Any:
        """The first value."""
        return self.values[0]

    def last(self) -> Any:
        """The last value."""
        return self.values[-1]

    def value(self, raw: Any) -> Any:
        """The value as the configuration takes it (as given)."""
        return raw

    def normal(self, raw: Any) -> Any:
        """The value as :meth:`suggest` gives it (as stored)."""
        return raw

    def describe(self) -> str:
        """The values in words."""
        return "one of " + ", ".join(json.dumps(v) for v in self.values)


@dataclass(frozen=True)
class IntRange:
    """Integers ``low, low + step, ... <= high`` (or log-uniform between low and high), in ``unit``."""

    low: int
    high: int
    step: int = 1
    log: bool = False
    unit: str = ""

    def suggest(self, trial, name: str) -> int:
        """Optuna's suggestion of an integer of the range."""
        return int(trial.suggest_int(name, self.low, self.high, step=self.step, log=self.log))

    def grid(self) -> list[int] | None:
        """Every integer of the range (None if more than :data:`MAX_POINTS`)."""
        count = (self.high - self.low) // self.step + 1
        return None if count > MAX_POINTS else list(range(self.low, self.high + 1, self.step))

    def first(self) -> int:
        """The low end."""
        return self.low

    def last(self) -> int:
        """The last value of the range."""
        return self.high - (self.high - self.low) % self.step

    def normal(self, raw: Any) -> int:
        """The value as :meth:`suggest` gives it."""
        return int(raw)

    def value(self, raw: Any) -> Any:
        """The integer, with its unit when the range has one (``"4 um"``)."""
        return f"{int(raw)} {self.unit}" if self.unit else int(raw)

    def describe(self) -> str:
        """The range in words."""
        step = f" step {self.step}" if self.step != 1 else ""
        return f"integers {self.low} ... {self.high}{step}{' (log)' if self.log else ''} {self.unit}".rstrip()


@dataclass(frozen=True)
class FloatRange:
    """Numbers in ``[low, high]``: every ``step`` from low (a discrete range), log-uniform with
    ``log``, uniform otherwise; in ``unit`` (the configuration's SI unit when empty)."""

    low: float
    high: float
    step: float | None = None
    log: bool = False
    unit: str = ""

    def suggest(self, trial, name: str) -> float:
        """Optuna's suggestion of a number of the range (rounded to 1e-9 on a step grid, so that
        0.1 + 0.2 is the 0.3 a list would give)."""
        return self.normal(trial.suggest_float(name, self.low, self.high, step=self.step, log=self.log))

    def normal(self, raw: Any) -> float:
        """The value as :meth:`suggest` gives it: on a step grid, rounded to 1e-9."""
        v = float(raw)
        return v if self.step is None else round(v, 9) + 0.0

    def grid(self) -> list[float] | None:
        """Every value of a stepped range (None for a continuous one or more than :data:`MAX_POINTS`)."""
        if self.step is None:
            return None
        count = round((self.high - self.low) / self.step) + 1
        if count > MAX_POINTS:
            return None
        return [round(self.low + k * self.step, 9) + 0.0 for k in range(count)]

    def first(self) -> float:
        """The low end."""
        return self.low

    def last(self) -> float:
        """The high end."""
        return self.high

    def value(self, raw: Any) -> Any:
        """The number, with its unit when the range has one (``"0.1 MPa"``)."""
        return f"{float(raw)!r} {self.unit}" if self.unit else float(raw)

    def describe(self) -> str:
        """The range in words."""
        how = f" step {self.step:g}" if self.step is not None else " (log)" if self.log else ""
        return f"numbers {self.low:g} ... {self.high:g}{how} {self.unit}".rstrip()


Kind = Choices | IntRange | FloatRange


def _read_choices(name: str, values: Any, _options: dict[str, Any]) -> Choices:
    if not isinstance(values, list) or not values:
        raise ConfigError(name, f"expected a non-empty list of values, got {values!r}")
    for v in values:
        if not isinstance(v, _VALUE):
            raise ConfigError(name, f"a choice is a string, a number or a boolean, got {v!r}")
    if len({json.dumps(v) for v in values}) != len(values):
        raise ConfigError(name, f"a value is given twice in {values!r}; give each once")
    return Choices(tuple(values))


def _range_ends(name: str, ends: Any, kind: str, number: Callable[[Any], bool]) -> tuple[Any, Any]:
    if not (isinstance(ends, list) and len(ends) == 2 and all(number(x) for x in ends)):
        raise ConfigError(name, f"expected {{{kind} = [low, high]}} with two {kind} numbers, got {ends!r}")
    low, high = ends
    if not low <= high:
        raise ConfigError(name, f"the range [{low}, {high}] is empty: low must not exceed high")
    return low, high


def _options(name: str, options: dict[str, Any]) -> tuple[bool, str]:
    log, unit = options.get("log", False), options.get("unit", "")
    if not isinstance(log, bool):
        raise ConfigError(f"{name}.log", f"expected true or false, got {log!r}")
    if not isinstance(unit, str):
        raise ConfigError(f"{name}.unit", f'expected a unit as a string (e.g. "MPa"), got {unit!r}')
    return log, unit.strip()


def _read_int(name: str, ends: Any, options: dict[str, Any]) -> IntRange:
    is_int = lambda x: isinstance(x, int) and not isinstance(x, bool)
    low, high = _range_ends(name, ends, "int", is_int)
    log, unit = _options(name, options)
    step = options.get("step", 1)
    if not is_int(step) or step < 1:
        raise ConfigError(f"{name}.step", f"expected an integer >= 1, got {step!r}")
    if log and (step != 1 or low < 1):
        raise ConfigError(f"{name}.log", "a log range of integers needs low >= 1 and step = 1")
    return IntRange(low, high, step, log, unit)


def _read_float(name: str, ends: Any, options: dict[str, Any]) -> FloatRange:
    is_num = lambda x: isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)
    low, high = _range_ends(name, ends, "float", is_num)
    log, unit = _options(name, options)
    step = options.get("step")
    if step is not None:
        if not is_num(step) or step <= 0:
            raise ConfigError(f"{name}.step", f"expected a number > 0, got {step!r}")
        if log:
            raise ConfigError(f"{name}.log", "a range is either stepped or log, not both")
        count = (high - low) / step
        if abs(count - round(count)) > 1e-9 * max(1.0, count):
            raise ConfigError(
                f"{name}.step", f"the range [{low:g}, {high:g}] is not a whole number of steps {step:g}"
            )
    if log and low <= 0:
        raise ConfigError(f"{name}.log", f"a log range needs low > 0, got {low:g}")
    return FloatRange(float(low), float(high), None if step is None else float(step), log, unit)


# The kinds of a dimension, by the key that introduces them in a table: reader(name, value,
# other options of the table) -> kind. A list of values is read as "choices".
PARAMETER_KINDS: dict[str, Callable[[str, Any, dict[str, Any]], Kind]] = {
    "choices": _read_choices,
    "int": _read_int,
    "float": _read_float,
}
# The options each kind allows besides its own key.
_KIND_OPTIONS = {"choices": (), "int": ("step", "log", "unit"), "float": ("step", "log", "unit")}


def read_kind(name: str, value: Any) -> Kind:
    """The kind of the ``[design.space]`` entry ``value`` (a list of choices or a kind table),
    checked; errors name the key ``name``."""
    if isinstance(value, list):
        return _read_choices(name, value, {})
    if not isinstance(value, dict):
        raise ConfigError(
            name, f"expected a list of values or a table such as {{int = [1, 8]}}, got {value!r}"
        )
    kinds = [k for k in value if k in PARAMETER_KINDS]
    if len(kinds) != 1:
        raise ConfigError(
            name, f"expected one kind of values ({', '.join(PARAMETER_KINDS)}), got {sorted(value)}"
        )
    kind = kinds[0]
    options = {k: v for k, v in value.items() if k != kind}
    for k in options:
        if k not in _KIND_OPTIONS[kind]:
            allowed = ", ".join(_KIND_OPTIONS[kind]) or "none"
            raise ConfigError(f"{name}.{k}", f"unknown option of {kind} values; allowed: {allowed}")
    return PARAMETER_KINDS[kind](name, value[kind], options)
