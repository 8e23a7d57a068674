"""The configuration schema: each parameter's TOML section, SI unit, kind and meaning, and the
reading of values as a configuration file writes them.

A configuration file groups the parameters in TOML tables (see :data:`SECTIONS`); a quantity is an
SI number or a string with units::

    [material]
    youngs_modulus = "10 MPa"
    density = "1.2 g/cm^3"
    [mesh]
    n = 20
    [load]
    pressure = "0.05 MPa"
    slider_velocity = "0.05 cm/s"

The parameters themselves, their defaults and their checks are
:class:`springblock.model.params.Parameters`.
"""

from __future__ import annotations

import difflib
import math
import numbers
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from springblock.errors import ConfigError
from springblock.units import to_si

DAMPING_MODES = ("absolute", "relative")
STIFFNESS_MODES = ("paper", "exact")
CHOICES = {"damping_mode": DAMPING_MODES, "stiffness": STIFFNESS_MODES}

# Why a value that Python refuses to read as an integer is refused.
TOO_MANY_DIGITS = "an integer of more than 4300 digits, far beyond any allowed value"

# Every integer below 2^53 is exactly a float; from 2^53 on, a float holds only some of them.
FLOAT_INTEGERS = 2**53


@dataclass(frozen=True)
class ParameterSpec:
    """Where a parameter lives in a configuration file, how it is read, and what it means."""

    section: str
    unit: str  # SI unit of the stored value ("" for pure numbers, "deg" for angles)
    kind: str  # "quantity", "int", "bool", "choice", "times" or "optional_quantity"
    doc: str


# One entry per field of Parameters: where it lives in a config file, its unit and meaning.
SPECS: dict[str, ParameterSpec] = {
    "youngs_modulus": ParameterSpec("material", "Pa", "quantity", "Young's modulus E of the elastic layer"),
    "density": ParameterSpec("material", "kg/m^3", "quantity", "mass density rho"),
    "nx": ParameterSpec("mesh", "", "int", "number of blocks along x"),
    "ny": ParameterSpec("mesh", "", "int", "number of blocks along y"),
    "spacing": ParameterSpec("mesh", "m", "quantity", "block spacing l = l_x = l_y"),
    "thickness": ParameterSpec("mesh", "m", "optional_quantity", "layer thickness l_z (default: l)"),
    "stiffness": ParameterSpec(
        "mesh", "", "choice", "'paper' (K_int = 3/8 E l_z) or 'exact' (K_int = 3/4 E l_z: mesh modulus E)"
    ),
    "pressure": ParameterSpec("load", "Pa", "quantity", "normal pressure P"),
    "slider_velocity": ParameterSpec("load", "m/s", "quantity", "slider speed v"),
    "sliding_angle": ParameterSpec("load", "deg", "quantity", "sliding direction theta from the x axis"),
    "mu_s_mean": ParameterSpec("friction", "", "quantity", "mean microscopic static coefficient (mu_s)_m"),
    "mu_s_sd": ParameterSpec("friction", "", "quantity", "standard deviation of mu_s"),
    "mu_d_mean": ParameterSpec("friction", "", "quantity", "mean microscopic dynamic coefficient (mu_d)_m"),
    "mu_d_sd": ParameterSpec("friction", "", "quantity", "standard deviation of mu_d"),
    "redraw_on_restick": ParameterSpec(
        "friction", "", "bool", "draw new coefficients when a block sticks again"
    ),
    "hold_on_reversal": ParameterSpec(
        "friction",
        "",
        "bool",
        "friction keeps opposing the step-start velocity once a stage velocity turns back",
    ),
    "damping": ParameterSpec("damping", "1/s", "quantity", "damping frequency gamma"),
    "damping_mode": ParameterSpec(
        "damping", "", "choice", "'absolute' (on v_i) or 'relative' (on v_i - v_j)"
    ),
    "neighbour_pull": ParameterSpec(
        "damping",
        "",
        "bool",
        "relative damping: moving neighbours pull on stuck blocks (detachment and static friction)",
    ),
    "time_step": ParameterSpec("run", "s", "quantity", "RK4 time step h"),
    "duration": ParameterSpec(
        "run",
        "s",
        "optional_quantity",
        "fixed simulated time (default: until full detachment + kinetic_duration)",
    ),
    "kinetic_duration": ParameterSpec("run", "s", "quantity", "time simulated after full detachment"),
    "max_duration": ParameterSpec(
        "run", "s", "optional_quantity", "cap on the simulated time when duration is not set"
    ),
    "sample_interval": ParameterSpec(
        "run", "s", "quantity", "interval between recorded samples of the time series"
    ),
    "snapshot_times": ParameterSpec("run", "s", "times", "times at which field snapshots are taken"),
    "seed": ParameterSpec("run", "", "int", "seed of the random friction coefficients"),
    "quiet_step": ParameterSpec(
        "run", "", "int", "steps covered by one coarse RK4 step while every contact block is stuck (1: off)"
    ),
    "quiet_margin": ParameterSpec(
        "run", "", "quantity", "quiet steps stop where a stuck block's force is this close to its threshold"
    ),
    "quiet_settle": ParameterSpec(
        "run",
        "",
        "quantity",
        "quiet steps wait for the free blocks' unbalanced force to fall below this share",
    ),
}

SECTIONS = ("material", "mesh", "load", "friction", "damping", "run", "surface", "maps")

# Sections that hold no parameters: the surface (springblock.surface) and the maps
# (springblock.model.maps), each read by its own module.
TABLES = ("surface", "maps")

# Keys that are accepted in a config but are not fields: they are converted on reading.
ALIASES = {
    "n": "mesh",  # n sets nx = ny = n
    "damping_ratio": "damping",  # gamma / omega, converted to damping
}


def read_toml(path: str | Path) -> dict[str, Any]:
    """Read a TOML configuration file, with errors that name the file."""
    path = Path(path)
    try:
        with open(path, "rb") as fh:
            return tomllib.load(fh)
    except FileNotFoundError:
        raise ConfigError(str(path), "configuration file not found") from None
    except IsADirectoryError:
        raise ConfigError(str(path), "is a directory, expected a TOML configuration file") from None
    except PermissionError:
        raise ConfigError(str(path), "configuration file not readable (permission denied)") from None
    except UnicodeDecodeError:
        raise ConfigError(str(path), "not a UTF-8 text file (a TOML configuration must be UTF-8)") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(str(path), f"not valid TOML ({exc})") from None
    except ValueError:  # Python reads no integer of more than 4300 digits
        raise ConfigError(str(path), f"not valid TOML ({TOO_MANY_DIGITS})") from None


def flatten_config(config: dict[str, Any]) -> dict[str, Any]:
    """Flatten the sections of a config into ``{key: value}``, checking each key's section.

    The ``surface`` and ``maps`` tables are left out: patterns are read by
    :mod:`springblock.surface`, maps by :mod:`springblock.model.maps`.
    """
    flat: dict[str, Any] = {}
    for section, table in config.items():
        if section not in SECTIONS:
            raise ConfigError(
                section, f"unknown section; allowed: {', '.join(SECTIONS)}" + suggest(section, SECTIONS)
            )
        if section in TABLES:
            continue
        if not isinstance(table, dict):
            raise ConfigError(section, "expected a table like [" + section + "]")
        for key, value in table.items():
            home = SPECS[key].section if key in SPECS else ALIASES.get(key)
            if home is None:
                raise ConfigError(f"{section}.{key}", "unknown parameter" + suggest(key))
            if home != section:
                raise ConfigError(f"{section}.{key}", f"belongs in the [{home}] section")
            flat[key] = value
    return flat


def suggest(key: str, choices=None) -> str:
    """A hint naming the closest of ``choices`` (default: every parameter name) to a mistyped
    ``key``, `` (did you mean '...'?)``, or "" when none is close."""
    choices = list(choices or (list(SPECS) + list(ALIASES)))
    close = difflib.get_close_matches(key, choices, n=1)
    return f" (did you mean '{close[0]}'?)" if close else ""


def brief(value: Any) -> str:
    """``value`` as an error message shows it: its repr, a huge integer by its number of digits, a
    long text cut to 60 characters."""
    if isinstance(value, int) and not isinstance(value, bool) and value.bit_length() > 100:
        return f"an integer of about {int(value.bit_length() * math.log10(2)) + 1} digits"
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def read_int(key: str, value: Any) -> int:
    """``value`` as an integer, exactly as written, or a ConfigError naming ``key``.

    An integer is taken as it is; a float only when it holds an integer below 2^53 (``n = 40.0``):
    from 2^53 on, a float does not hold every integer (2^53 + 1 would become 2^53), so it must be
    written as an integer. A string is refused, also one of digits (``n = "120"``): integers take
    no units, and a quoted number is more likely a mistake than a number."""
    if isinstance(value, numbers.Integral) and not isinstance(value, bool):
        return int(value)
    if isinstance(value, numbers.Real) and not isinstance(value, bool):
        x = float(value)
        if math.isfinite(x) and x == int(x):
            if abs(x) < FLOAT_INTEGERS:
                return int(x)
            raise ConfigError(
                key,
                f"{value!r} is a floating-point number of 2^53 or more, which cannot hold every integer; "
                "write it as an integer (digits only, no decimal point or exponent)",
            )
    if isinstance(value, str):
        quoted = " (a string: write the number without quotes)" if _is_number(value) else ""
        raise ConfigError(key, f"expected an integer, got the string {brief(value)}{quoted}")
    raise ConfigError(key, f"expected an integer, got {brief(value)}")


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _read_bool(key: str, value: Any) -> bool:
    if isinstance(value, bool):
        return value
    if isinstance(value, str) and value.lower() in ("true", "false", "yes", "no", "1", "0"):
        return value.lower() in ("true", "yes", "1")
    raise ConfigError(key, f"expected true or false, got {value!r}")


def read_value(key: str, value: Any) -> Any:
    """``value`` of parameter ``key`` as a user writes it (a number, a string with units, ...) in SI units."""
    spec = SPECS[key]
    if spec.kind == "int":
        return read_int(key, value)
    if spec.kind == "bool":
        return _read_bool(key, value)
    if spec.kind == "choice":
        if value not in CHOICES[key]:
            raise ConfigError(key, f"must be one of {', '.join(CHOICES[key])}, got {value!r}")
        return value
    if spec.kind == "times":
        if isinstance(value, (str, int, float)) and not isinstance(value, bool):
            value = [value]
        if not isinstance(value, (list, tuple)):
            raise ConfigError(key, f"expected a list of times, got {value!r}")
        return tuple(to_si(key, v, spec.unit) for v in value)
    if spec.kind == "optional_quantity" and (
        value is None or (isinstance(value, str) and value.lower() == "none")
    ):
        return None
    return to_si(key, value, spec.unit)
