"""Typed records of the kernel interface: the constants, per-block arrays, outputs and work arrays
of a run, as named tuples that Numba compiles into plain structs. Reading a scalar field costs
nothing; reading an array field takes a reference to the array (two atomic operations), so the
step loop unpacks its records once, before its loop.

The step loop (``advance.advance``) takes

- :class:`Constants`: every scalar of a run (SI units), fixed for its whole length;
- :class:`Contact`: the per-block constants (contact mask, normal force);
- :class:`Material`: the springs, masses and threshold distributions, one float for the whole
  mesh or one value per bond or block (``material.py``);
- :class:`BlockState`: the evolving per-block arrays, modified in place;
- :class:`Records`: the sampled series, snapshots and running statistics, written in place;

and works in a :class:`Work` record of its own (:func:`work_arrays`). ``engine/run.py`` builds
the first five. The layout of the statistics arrays is given by the ``I_*`` and ``F_*`` indices.
"""

from __future__ import annotations

from typing import NamedTuple

import numba as nb
import numpy as np

from springblock.engine.kernels.options import INLINE
from springblock.engine.kernels.springs import bond_arrays

# Layout of the statistics arrays Records.istat (integers) and Records.fstat (floats), kept from
# one call of the step loop to the next: the step of the running peak of mu and of full
# detachment (-1 until then), the number of kinetic steps summed, of contact blocks that have
# slipped at least once and of blocks slipping now, of steps skipped by the event skip, and the
# index of the next requested snapshot; the running peak of mu (-1 at the start), the kinetic sum
# of mu and the last mu; the number of steps covered by coarse quiet steps (quiet.py).
I_PEAK_STEP, I_FULL_STEP, I_KIN_STEPS, I_N_EVER, I_N_SLIP, I_N_SKIPPED, I_NEXT_SNAP, I_N_QUIET = range(8)
F_MU_PEAK, F_MU_KIN_SUM, F_MU_LAST = range(3)
N_ISTAT, N_FSTAT = 8, 3

# Planes of a field snapshot (Records.snaps[slot]), and its first two slots: the static peak and
# full detachment; slot 2 + k is the snapshot at Records.snap_steps[k].
SNAPSHOT_FIELDS = ("ux", "uy", "vx", "vy", "fx", "fy", "slipping")
PEAK_SLOT, FULL_SLOT = 0, 1


class Constants(NamedTuple):
    """Every scalar of a run, fixed for its whole length (SI units)."""

    l: float  # block spacing [m]
    Vx: float  # slider velocity [m/s], x component
    Vy: float  # slider velocity [m/s], y component
    F_N: float  # total normal load [N]
    n_contact: int  # number of contact blocks (at least 1: it divides the counts of blocks)
    n_free: int  # number of non-contact blocks
    damping_law: int  # code of the damping law (damping.DAMPING_LAWS)
    bond_damped: bool  # the damping law acts along the bonds
    gamma_m: float  # gamma m [kg/s], the coefficient of a damping law along the bonds
    damping_pull: bool  # the bond damping of moving neighbours acts on stuck blocks (neighbour_pull)
    redraw: bool  # a block that sticks again draws new coefficients
    seed: int  # seed of the coefficient draws
    h: float  # time step [s]
    event_skip: bool  # jump over steps in which every block is stuck (docs/model.md section 5.3)
    sparse_ok: bool  # work block by block while few blocks move (docs/model.md section 5.4)
    stop_at_full: bool  # return after the step of full detachment
    steps_per_sample: int  # the series are sampled every this many steps
    quiet_step: int  # steps covered by one coarse step while every contact block is stuck (1: off)
    quiet_margin: float  # relative distance to a threshold below which quiet steps are refused
    settle_force: float  # largest unbalanced force on a free block for quiet steps [N] (quiet_settle)


class Contact(NamedTuple):
    """Per-block constants, shape (nx, ny)."""

    mask: np.ndarray  # bool: the block touches the plane
    fn: np.ndarray  # its normal force F_n [N] (0 off the contact)


class Material(NamedTuple):
    """The springs, masses and friction distributions: each a float, the same for the whole mesh
    (a run without maps), or an array, one value per bond or block (a run with maps; the kernels
    read both through ``material.at``). Bond stiffnesses are laid out as the bond arrays
    (``springs.py``), the others have shape (nx, ny)."""

    k_e: float | np.ndarray  # stiffness of the bonds (i, j) -> (i+1, j) [N/m]: K_int
    k_n: float | np.ndarray  # (i, j) -> (i, j+1): K_int
    k_d: float | np.ndarray  # (i, j) -> (i+1, j+1): K_int / 2
    k_a: float | np.ndarray  # (i, j+1) -> (i+1, j): K_int / 2
    K_s: float | np.ndarray  # stiffness of the shear spring to the slider [N/m]
    inv_m: float | np.ndarray  # 1 / mass of the block [1/kg]
    drag: float | np.ndarray  # coefficient of the drag -drag v on the block [kg/s]: gamma m, or 0
    mu_s_mean: float | np.ndarray  # the distributions of the coefficients drawn at a re-stick
    mu_s_sd: float | np.ndarray
    mu_d_mean: float | np.ndarray
    mu_d_sd: float | np.ndarray


class BlockState(NamedTuple):
    """The evolving per-block arrays, shape (nx, ny), modified in place (the arrays of
    :class:`springblock.engine.run.State`)."""

    ux: np.ndarray  # displacement from the rest position [m]
    uy: np.ndarray
    vx: np.ndarray  # velocity [m/s]
    vy: np.ndarray
    slipping: np.ndarray  # int8: 1 while a contact block slips
    ever: np.ndarray  # int8: 1 once it has slipped
    mu_s: np.ndarray  # current coefficients
    mu_d: np.ndarray
    draws: np.ndarray  # int64: number of the coefficient draw in use


class Records(NamedTuple):
    """What the step loop records, written in place: the series sampled every
    ``steps_per_sample`` steps (index n // steps_per_sample), the field snapshots and the running
    statistics (layout: ``I_*``, ``F_*``)."""

    mu: np.ndarray  # |sum F_fr| / F_N
    ffx: np.ndarray  # sum F_fr [N]
    ffy: np.ndarray
    slx: np.ndarray  # force on the slider [N]
    sly: np.ndarray
    slip: np.ndarray  # fraction of the contact blocks slipping
    ever: np.ndarray  # fraction that have slipped at least once
    snap_steps: np.ndarray  # int64, increasing: the steps of the requested snapshots
    snaps: np.ndarray  # float32 (slot, plane, nx, ny): see SNAPSHOT_FIELDS (fx, fy: F_mot)
    snap_time: np.ndarray  # time of each slot [s] (NaN while empty)
    istat: np.ndarray  # int64 statistics
    fstat: np.ndarray  # float statistics


class Work(NamedTuple):
    """Work arrays of one call of the step loop, shape (nx, ny) unless noted."""

    B: tuple  # spring bond arrays (springs.py)
    D: tuple  # damping bond arrays (damping.py; empty unless the law acts along the bonds)
    thr: np.ndarray  # mu_s F_n
    fric: np.ndarray  # mu_d F_n
    fmx: np.ndarray  # F_mot at the step start
    fmy: np.ndarray
    kx: np.ndarray  # accelerations at the current RK4 stage
    ky: np.ndarray
    dux: np.ndarray  # RK4 sums k1 + 2 k2 + 2 k3 of the displacement and velocity
    duy: np.ndarray
    dvx: np.ndarray
    dvy: np.ndarray
    pax: np.ndarray  # stage points, two buffers (a, b): displacements p, velocities q
    pay: np.ndarray
    qax: np.ndarray
    qay: np.ndarray
    pbx: np.ndarray
    pby: np.ndarray
    qbx: np.ndarray
    qby: np.ndarray
    moving: np.ndarray  # int8: the block moves in this step (slipping or non-contact)
    fel_x: np.ndarray  # sparse mode: elastic forces, kept up to date
    fel_y: np.ndarray
    mi: np.ndarray  # int32 (nx ny): sparse mode: the moving blocks of this step
    mj: np.ndarray
    row_f: np.ndarray  # (nx, 4): per-row sums of F_fr and of the shear spring forces
    row_i: np.ndarray  # int64 (nx, 2): per-row counts
    saved: tuple  # quiet stepping: (ux, uy, vx, vy) saved before a coarse step ((0, 0) when off)


@nb.njit(**INLINE)
def work_arrays(c, contact, st):
    """The :class:`Work` record of a call (allocated per call: a call covers many steps)."""
    nx, ny = st.ux.shape
    quiet_shape = (nx, ny) if c.quiet_step > 1 else (0, 0)
    return Work(
        bond_arrays(nx, ny),
        bond_arrays(nx, ny) if c.bond_damped else bond_arrays(0, 0),
        st.mu_s * contact.fn,
        st.mu_d * contact.fn,
        np.empty((nx, ny)),
        np.empty((nx, ny)),
        np.empty((nx, ny)),
        np.empty((nx, ny)),
        np.empty((nx, ny)),
        np.empty((nx, ny)),
        np.empty((nx, ny)),
        np.empty((nx, ny)),
        np.empty((nx, ny)),
        np.empty((nx, ny)),
        np.empty((nx, ny)),
        np.empty((nx, ny)),
        np.empty((nx, ny)),
        np.empty((nx, ny)),
        np.empty((nx, ny)),
        np.empty((nx, ny)),
        np.zeros((nx, ny), np.int8),
        np.zeros((nx, ny)),
        np.zeros((nx, ny)),
        np.zeros(nx * ny, np.int32),
        np.zeros(nx * ny, np.int32),
        np.zeros((nx, 4)),
        np.zeros((nx, 2), np.int64),
        (np.empty(quiet_shape), np.empty(quiet_shape), np.empty(quiet_shape), np.empty(quiet_shape)),
    )
