"""The parameters of a spring-block run (:class:`Parameters`), in SI units, and their checks.

:class:`Parameters` holds the paper's defaults (Costagliola, Bosia & Pugno 2018, section 2) and
the constants derived from them (``K_int``, ``K_s``, ``m``, ``omega``, ``F_N``).  It is immutable
and validated on construction: every invalid value raises :class:`~springblock.errors.ConfigError`
naming the parameter and the allowed range. How configuration files name, group and write the
parameters is :mod:`springblock.model.schema`, whose names are also importable from here.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from springblock.errors import ConfigError
from springblock.model.extremes import check_derived
from springblock.model.lattice import stability_limit
from springblock.model.run_length import check_run_length
from springblock.model.schema import (
    ALIASES,
    CHOICES,
    DAMPING_MODES,
    SECTIONS,
    SPECS,
    STIFFNESS_MODES,
    brief,
    flatten_config,
    read_int,
    read_toml,
    read_value,
    suggest,
)
from springblock.units import to_si

__all__ = [
    "ALIASES",
    "CHOICES",
    "DAMPING_MODES",
    "SECTIONS",
    "SPECS",
    "STIFFNESS_MODES",
    "Parameters",
    "flatten_config",
    "parameter_warnings",
    "read_int",
    "read_toml",
]

# The relative change of a time by its rounding to whole steps above which it is warned of.
ROUNDING_WARNED = 0.01


@dataclass(frozen=True)
class Parameters:
    """Parameters of one run, in SI units (defaults: the paper's, section 2 and docs/model.md section 7).

    Attributes
    ----------
    youngs_modulus : float
        Young's modulus E [Pa]. Default 10 MPa.
    density : float
        Density rho [kg/m^3]. Default 1.2 g/cm^3.
    nx, ny : int
        Blocks along x and y (>= 2). Default 120 x 120, the paper's pattern studies.
    spacing : float
        Block spacing l = l_x = l_y [m]. Default 1e-3 cm.
    thickness : float or None
        Layer thickness l_z [m]; None means l_z = l (the paper's choice).
    stiffness : str
        ``"paper"`` (default): K_int = 3/8 E l_z, the paper's formula, with which the mesh is an
        isotropic sheet of Poisson ratio 1/3 but Young's modulus 4/3 K_int / l_z = E/2;
        ``"exact"``: K_int = 3/4 E l_z, so that the mesh's Young's modulus is E. The shear
        springs are K_s = 3/8 E l^2 / l_z in both (paper section 2, from G = 3/8 E).
    pressure : float
        Normal pressure P [Pa]. Default 0.05 MPa.
    slider_velocity : float
        Slider speed v [m/s]. Default 0.05 cm/s.
    sliding_angle : float
        Sliding direction theta [deg] from the x axis. Default 0.
    mu_s_mean, mu_s_sd, mu_d_mean, mu_d_sd : float
        Gaussian distributions of the microscopic coefficients, 1.0(1) and 0.50(5).
    redraw_on_restick : bool
        Draw new coefficients for a block each time it sticks again. Default True.
    hold_on_reversal : bool
        In the step in which a slipping block stops, its kinetic friction keeps opposing the
        velocity of the step start once an RK4 stage velocity has turned by 90 degrees or more
        (default True). False is the literal scheme in which friction follows every stage
        velocity; it flips within that step and re-sticks the block a step or two late.
    damping : float
        Damping frequency gamma [1/s]. Default 500 1/ms (gamma/omega ~ 0.09).
    damping_mode : str
        ``"absolute"``: F_d,i = -gamma m v_i (default); ``"relative"``:
        F_d,i = -gamma m sum_j (v_i - v_j) over the 8 neighbours.
    neighbour_pull : bool
        With relative damping only: a stuck contact block feels the damping pull of its moving
        neighbours, gamma m sum_j v_j, in its detachment test and in the static friction that
        holds it (docs/model.md section 4). Default False: a stuck block's damping force is not
        computed, as in the paper's text. Not with quiet stepping.
    time_step : float
        RK4 step h [s]. Default 1e-8 s.
    duration : float or None
        If set, the run covers exactly this simulated time [s].
    kinetic_duration : float
        If ``duration`` is None, the run stops this long [s] after full detachment. Default 0.4 ms.
    max_duration : float or None
        If ``duration`` is None, the run stops at this time [s] at the latest, even without full
        detachment; None means five times the time a block of mean threshold needs to detach
        under the bare shear spring, plus ``kinetic_duration``.
    sample_interval : float
        Interval [s] between recorded samples; rounded to a whole number of steps. Default 1e-7 s.
    snapshot_times : tuple of float
        Times [s] at which field snapshots are taken (besides the static peak and full
        detachment), each at the nearest time step.
    seed : int
        Seed of the friction coefficients (>= 0): one seed reproduces a run bit for bit.
    quiet_step : int
        Quiet stepping (docs/model.md section 5.5): while every contact block is stuck, one RK4
        step covers this many time steps (the non-contact blocks move alone), and the stretch is
        redone at ``time_step`` where a detachment could fall inside it. 1 (default): off, every
        step is ``time_step``. At most half the RK4 stability limit of the mesh in all.
    quiet_margin : float
        A coarse quiet step is redone at ``time_step`` when, at its end, a stuck contact block's
        |F_mot| is above (1 - quiet_margin) times its threshold (0 < quiet_margin < 1). Default 1e-3.
    quiet_settle : float
        Coarse quiet steps start only once the largest unbalanced force |F_mot - gamma m v| on a
        non-contact block (the transient of the last event) is at most this fraction of the mean
        static threshold (mu_s)_m F_n (> 0; default 1: no wait in practice).
    """

    youngs_modulus: float = 10e6
    density: float = 1200.0
    nx: int = 120
    ny: int = 120
    spacing: float = 1e-5
    thickness: float | None = None
    stiffness: str = "paper"
    pressure: float = 0.05e6
    slider_velocity: float = 5e-4
    sliding_angle: float = 0.0
    mu_s_mean: float = 1.0
    mu_s_sd: float = 0.1
    mu_d_mean: float = 0.5
    mu_d_sd: float = 0.05
    redraw_on_restick: bool = True
    hold_on_reversal: bool = True
    damping: float = 5e5
    damping_mode: str = "absolute"
    neighbour_pull: bool = False
    time_step: float = 1e-8
    duration: float | None = None
    kinetic_duration: float = 4e-4
    max_duration: float | None = None
    sample_interval: float = 1e-7
    snapshot_times: tuple[float, ...] = field(default_factory=tuple)
    seed: int = 0
    quiet_step: int = 1
    quiet_margin: float = 1e-3
    quiet_settle: float = 1.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "snapshot_times", tuple(float(t) for t in self.snapshot_times))
        _validate(self)

    # ----- derived constants (paper section 2) -----
    @property
    def lz(self) -> float:
        """Layer thickness l_z [m]."""
        return self.spacing if self.thickness is None else self.thickness

    @property
    def K_int(self) -> float:
        """Stiffness of the axial springs [N/m] (diagonal springs: K_int/2): 3/8 E l_z as in the
        paper, or 3/4 E l_z with ``stiffness = "exact"``."""
        factor = 3.0 / 8.0 if self.stiffness == "paper" else 3.0 / 4.0
        return factor * self.youngs_modulus * self.lz

    @property
    def K_s(self) -> float:
        """Stiffness of the shear spring of each block to the slider [N/m]: G l^2 / l_z with
        G = 3/8 E, i.e. the paper's K_int l^2 / l_z^2."""
        return 3.0 / 8.0 * self.youngs_modulus * self.spacing**2 / self.lz

    @property
    def mesh_youngs_modulus(self) -> float:
        """In-plane Young's modulus [Pa] of the spring mesh, 4/3 K_int / l_z (plane stress)."""
        return 4.0 / 3.0 * self.K_int / self.lz

    @property
    def mesh_shear_modulus(self) -> float:
        """In-plane shear modulus [Pa] of the spring mesh, K_int / (2 l_z)."""
        return 0.5 * self.K_int / self.lz

    @property
    def mass(self) -> float:
        """Block mass m = rho l^2 l_z [kg]."""
        return self.density * self.spacing**2 * self.lz

    @property
    def omega(self) -> float:
        """Internal frequency omega = sqrt(K_int / m) [rad/s]."""
        return math.sqrt(self.K_int / self.mass)

    @property
    def damping_ratio(self) -> float:
        """gamma / omega (dimensionless); the paper quotes damping this way."""
        return self.damping / self.omega

    @property
    def n_blocks(self) -> int:
        return self.nx * self.ny

    @property
    def F_N(self) -> float:
        """Total normal force F_N = P l^2 N_x N_y [N], the same for every pattern."""
        return self.pressure * self.spacing**2 * self.nx * self.ny

    def F_n(self, n_contact: int) -> float:
        """Normal force on each contact block [N] when the load is shared by ``n_contact`` blocks."""
        if n_contact < 1:
            raise ConfigError("surface", "the contact mask has no contact block; at least one is needed")
        return self.F_N / n_contact

    @property
    def slider_direction(self) -> tuple[float, float]:
        """Unit vector (cos theta, sin theta) of the sliding direction."""
        a = math.radians(self.sliding_angle)
        return (math.cos(a), math.sin(a))

    @property
    def steps_per_sample(self) -> int:
        return max(1, round(self.sample_interval / self.time_step))

    @property
    def static_time_estimate(self) -> float:
        """Time [s] for a block of mean threshold to detach under its bare shear spring on a
        smooth surface: (mu_s)_m P l^2 / (K_s v). Sets the scale of the static phase."""
        return self.mu_s_mean * self.pressure * self.spacing**2 / (self.K_s * self.slider_velocity)

    def replace(self, **changes: Any) -> Parameters:
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)

    def with_damping_ratio(self, ratio: float) -> Parameters:
        """A copy with gamma = ratio * omega."""
        return self.replace(damping=ratio * self.omega)

    # ----- conversion -----
    def to_dict(self) -> dict[str, Any]:
        """Every field, SI units (see :data:`SPECS` for the unit of each)."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}

    def to_attrs(self) -> dict[str, Any]:
        """Flat attributes for a NetCDF file: ``param_<name>`` values and ``param_<name>_units``.

        None becomes the string "none" and tuples become lists, since NetCDF has no null.
        """
        out: dict[str, Any] = {}
        for name, value in self.to_dict().items():
            if value is None:
                value = "none"
            elif isinstance(value, bool):
                value = int(value)
            elif isinstance(value, tuple):
                value = list(value) if value else "none"
            out[f"param_{name}"] = value
            out[f"param_{name}_units"] = SPECS[name].unit or "1"
        return out

    @classmethod
    def from_attrs(cls, attrs: dict[str, Any]) -> Parameters:
        kwargs: dict[str, Any] = {}
        for name, spec in SPECS.items():
            key = f"param_{name}"
            if key not in attrs:
                continue
            v = attrs[key]
            if isinstance(v, str) and v == "none":
                v = () if spec.kind == "times" else None
            elif spec.kind == "bool":
                v = bool(v)
            elif spec.kind in ("int",):
                v = int(v)
            elif spec.kind == "times":
                v = tuple(float(x) for x in (v if hasattr(v, "__len__") else [v]))
            elif spec.kind == "choice":
                v = str(v)
            else:
                v = float(v)
            kwargs[name] = v
        return cls(**kwargs)

    @classmethod
    def from_mapping(cls, config: dict[str, Any], base: Parameters | None = None) -> Parameters:
        """Build from a nested mapping as read from a TOML file (sections of :data:`SECTIONS`).

        The ``[surface]`` table is not read here (see :mod:`springblock.surface`).
        """
        return cls.from_flat(flatten_config(config), base)

    @classmethod
    def from_flat(cls, flat: dict[str, Any], base: Parameters | None = None) -> Parameters:
        """Build from ``{key: value}`` with values as a user writes them (numbers or strings with
        units), on top of ``base`` (default: the paper's defaults)."""
        base = base or cls()
        kwargs: dict[str, Any] = {}
        ratio = None
        for key, value in flat.items():
            if key == "n":
                n = read_int(key, value)
                kwargs["nx"] = kwargs["ny"] = n
            elif key == "damping_ratio":
                ratio = to_si(key, value, "")
                if not ratio > 0:
                    raise ConfigError(key, f"must be > 0, got {ratio:g}")
            elif key in SPECS:
                kwargs[key] = read_value(key, value)
            else:
                raise ConfigError(key, "unknown parameter" + suggest(key))
        if ratio is not None:
            if "damping" in flat:
                raise ConfigError("damping_ratio", "give either damping or damping_ratio, not both")
            kwargs["damping"] = 1.0  # placeholder so that omega can be computed with the new values
            provisional = base.replace(**kwargs)
            kwargs["damping"] = ratio * provisional.omega
        return base.replace(**kwargs)

    @classmethod
    def from_toml(cls, path: str | Path) -> Parameters:
        return cls.from_mapping(read_toml(path))


def parameter_warnings(p: Parameters) -> list[str]:
    """What these parameters allow but probably do not mean, one message per case; the commands
    print each once as a warning (``springblock: warning: ...``) and run as written.

    - ``mu_d_mean`` above ``mu_s_mean``: each block's mu_d is clipped at its mu_s (docs/model.md
      section 3), so the kinetic coefficients are not the distribution asked for.
    - A duration (``duration``, or ``kinetic_duration`` and ``max_duration``) or the
      ``sample_interval`` that the rounding to a whole number of time steps changes by more than
      1 %: the run takes the nearest whole number of steps (a change of at most half a step, which
      matters only for a time of a few steps).
    - A ``sample_interval`` not shorter than a run of fixed ``duration``: the series holds only its
      first sample (the coefficients do not depend on it). The series holds the samples of steps
      0, k, 2k, ... before the end, k = ``steps_per_sample``.
    - Snapshot times that fall on the same time step (each is taken at the nearest step): one
      snapshot is taken for them.
    """
    out = []
    if p.mu_d_mean > p.mu_s_mean:
        out.append(
            f"mu_d_mean ({p.mu_d_mean:g}) is above mu_s_mean ({p.mu_s_mean:g}): each block's mu_d is "
            "clipped at its mu_s (docs/model.md section 3), so most blocks slide with mu_d = mu_s"
        )
    h = p.time_step
    used = ("duration",) if p.duration is not None else ("kinetic_duration", "max_duration")
    for key in (*used, "sample_interval"):
        t = getattr(p, key)
        if t is None:
            continue
        n = max(1, round(t / h))
        if abs(n * h - t) > ROUNDING_WARNED * t:
            out.append(
                f"{key}: {t:g} s is not a whole number of time steps ({h:g} s); it is taken as "
                f"{n} step{'s' if n > 1 else ''} = {n * h:.6g} s"
            )
    if p.duration is not None and p.steps_per_sample > 1 and p.steps_per_sample >= round(p.duration / h):
        out.append(
            f"sample_interval: {p.sample_interval:g} s is not shorter than the run (duration "
            f"{p.duration:g} s): the series holds only its first sample"
        )
    steps = {round(t / h) for t in p.snapshot_times}
    if len(steps) < len(p.snapshot_times):
        out.append(
            f"snapshot_times: {len(p.snapshot_times) - len(steps)} of the {len(p.snapshot_times)} times "
            f"fall on the time step of another ({h:g} s): {len(steps)} snapshots are taken"
        )
    return out


def _check(ok: bool, key: str, message: str) -> None:
    if not ok:
        raise ConfigError(key, message)


def _finite_positive(p: Parameters, key: str, unit: str) -> None:
    v = getattr(p, key)
    _check(
        isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) and v > 0,
        key,
        f"must be a finite number > 0 {unit}, got {brief(v)}",
    )


def _validate(p: Parameters) -> None:
    # Types first, so that the range checks below compare numbers.
    for name, spec in SPECS.items():
        v = getattr(p, name)
        if spec.kind == "int":
            _check(
                isinstance(v, int) and not isinstance(v, bool), name, f"must be an integer, got {brief(v)}"
            )
        elif spec.kind == "bool":
            _check(isinstance(v, bool), name, f"must be true or false, got {brief(v)}")
        elif spec.kind in ("quantity", "optional_quantity"):
            if v is None and spec.kind == "optional_quantity":
                continue
            _check(
                isinstance(v, (int, float)) and not isinstance(v, bool),
                name,
                f"must be a number, got {brief(v)}",
            )
            _check(_finite(v), name, f"must be finite, got {brief(v)}")
    for key, unit in (
        ("youngs_modulus", "Pa"),
        ("density", "kg/m^3"),
        ("spacing", "m"),
        ("pressure", "Pa"),
        ("slider_velocity", "m/s"),
        ("time_step", "s"),
        ("kinetic_duration", "s"),
        ("sample_interval", "s"),
    ):
        _finite_positive(p, key, unit)
    for key in ("thickness", "duration", "max_duration"):
        if getattr(p, key) is not None:
            _finite_positive(p, key, SPECS[key].unit)
    _check(p.nx >= 2, "nx", f"must be an integer >= 2, got {brief(p.nx)}")
    _check(p.ny >= 2, "ny", f"must be an integer >= 2, got {brief(p.ny)}")
    _check(p.nx * p.ny <= 10**8, "nx*ny", f"at most 1e8 blocks, got {brief(p.nx * p.ny)}")
    _check(
        -360.0 <= p.sliding_angle <= 360.0,
        "sliding_angle",
        f"must be in [-360, 360] deg, got {p.sliding_angle}",
    )
    for key in ("mu_s_mean", "mu_d_mean", "mu_s_sd", "mu_d_sd"):
        _check(getattr(p, key) >= 0, key, f"must be >= 0, got {getattr(p, key)}")
    _check(p.mu_s_mean > 0, "mu_s_mean", f"must be > 0, got {p.mu_s_mean}")
    _check(p.damping >= 0, "damping", f"must be >= 0 1/s, got {p.damping}")
    for key, allowed in CHOICES.items():
        _check(
            getattr(p, key) in allowed,
            key,
            f"must be one of {', '.join(allowed)}, got {brief(getattr(p, key))}",
        )
    _check(p.seed >= 0, "seed", f"must be an integer >= 0, got {brief(p.seed)}")
    _check(p.seed < 2**63, "seed", f"must be < 2^63, got {brief(p.seed)}")
    for t in p.snapshot_times:
        _check(math.isfinite(t) and t >= 0, "snapshot_times", f"must be finite times >= 0 s, got {t!r}")
    # Constants derived from extreme values overflow or underflow before they are used.
    check_derived(p)
    # Stability of RK4 on the stiffest mode of this mesh (see springblock.model.lattice).
    h_max = stability_limit(p)
    _check(
        p.time_step <= h_max,
        "time_step",
        f"{p.time_step:g} s is above the RK4 stability limit of this mesh; "
        f"allowed range 0 < time_step <= {h_max:.3g} s",
    )
    _check(p.quiet_step >= 1, "quiet_step", f"must be an integer >= 1, got {brief(p.quiet_step)}")
    q_max = max(1, int(min(0.5 * h_max / p.time_step, 1e9)))  # a tiny step: inf, kept finite
    _check(p.quiet_step <= q_max, "quiet_step", f"allowed range 1 <= quiet_step <= {q_max} (RK4 limit / 2)")
    _check(0.0 < p.quiet_margin < 1.0, "quiet_margin", f"must be in (0, 1), got {brief(p.quiet_margin)}")
    _check(p.quiet_settle > 0, "quiet_settle", f"must be > 0, got {brief(p.quiet_settle)}")
    _check(
        not p.neighbour_pull or p.damping_mode == "relative",
        "neighbour_pull",
        "applies to relative damping only (damping_mode = 'relative'), "
        f"got damping_mode = {p.damping_mode!r}",
    )
    _check(
        not (p.neighbour_pull and p.quiet_step > 1),
        "neighbour_pull",
        f"cannot be combined with quiet stepping (quiet_step = 1), got quiet_step = {p.quiet_step}",
    )
    _check(
        p.sample_interval >= p.time_step,
        "sample_interval",
        f"must be >= time_step ({p.time_step:g} s), got {p.sample_interval:g} s",
    )
    check_run_length(p)


def _finite(v: float) -> bool:
    try:
        return math.isfinite(v)
    except OverflowError:  # an integer beyond the largest float
        return False
