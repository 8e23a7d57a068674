"""The time loop of a run: :class:`Run` advances the state in chunks and decides where the run ends.

:func:`simulate` is the entry point: ``simulate(params, contact=None) -> Result``. The state is
plain data (:class:`State`, ``state.py``); the compiled step loop of :mod:`springblock.engine.kernels`
advances it, chunk by chunk, each chunk checked (``safety.py``) and the whole run savable
(``checkpoint.py``). The run ends:

- with ``params.duration`` set, after exactly that simulated time;
- otherwise ``params.kinetic_duration`` after full detachment (every contact block has slipped at
  least once), or at ``params.max_duration`` if full detachment never comes.
"""

from __future__ import annotations

import json
import math
import time as _time

import numba
import numpy as np

from springblock.engine import kernels as K
from springblock.engine.budget import check as check_budget
from springblock.engine.checkpoint import (
    checkpoint_arrays,
    checkpoint_maps,
    read_checkpoint,
    restore_run_arrays,
    write_checkpoint,
)
from springblock.engine.kernels.laws import Law
from springblock.engine.material import material, normal_forces
from springblock.engine.safety import likely_cause, numerical_problem, restore_safety_copy, safety_copy
from springblock.engine.state import State, block_state, init_state
from springblock.errors import ConfigError, NumericalError
from springblock.model.map_values import check_maps
from springblock.model.maps import Maps
from springblock.model.params import Parameters
from springblock.surface import check_mask

# Meshes at least this large run the row-parallel kernel by default; smaller ones the serial one.
# A dense step is 16 passes, each ending at a barrier: below ~1e5 blocks a pass is so short that
# a thread descheduled by any other process on the machine stalls the whole step (measured: at
# N = 120 on a loaded 2-core machine the parallel kernel was up to 10x slower than the serial
# one, on an idle one 1.5-1.9x faster). Ask for threads explicitly to use them on smaller meshes;
# ensembles and sweeps run single-threaded workers side by side instead.
PARALLEL_MIN_BLOCKS = 250_000

# The sampled series of a run, in the order of the kernels' Records.
SERIES = K.Records._fields[: K.Records._fields.index("snap_steps")]

# True in the worker processes of an ensemble or sweep (executors.py): runs side by side, one
# thread each, so the default is the serial kernel whatever the mesh size.
_SINGLE_THREADED = False


def single_threaded() -> None:
    """Make the serial kernel this process's default for every mesh size (worker processes)."""
    global _SINGLE_THREADED
    _SINGLE_THREADED = True


class Run:
    """One run of the model: the state, its work arrays and its records, advanced in chunks.

    :func:`simulate` is the usual entry point; use this class to drive a run step by step
    (``advance``), to start from a prepared :class:`State`, or to run a frictionless mesh
    (``contact`` all False, allowed here only).

    Parameters are those of :func:`simulate`; ``state`` replaces the initial state; ``sparse``
    (default true) lets the kernel work block by block while few blocks move (same results).
    ``kernel`` is the compiled step loop of the run, ``constants`` the scalars it takes and
    ``material`` its springs, masses and threshold distributions (:meth:`kernel_records`);
    ``maps`` the maps of the run and ``map_arrays`` their values (empty without maps).
    """

    def __init__(
        self,
        params: Parameters,
        contact=None,
        *,
        maps: Maps | dict | None = None,
        parallel: bool | None = None,
        threads: int | None = None,
        event_skip: bool = True,
        state: State | None = None,
        allow_no_contact: bool = False,
        sparse: bool = True,
    ):
        if allow_no_contact and contact is not None and not np.asarray(contact).any():
            contact = np.zeros((params.nx, params.ny), dtype=bool)
        else:
            contact = check_mask(contact, params.nx, params.ny)
        self.params = params
        self.contact = contact
        self.n_contact = int(np.count_nonzero(contact))
        self.maps = maps if isinstance(maps, Maps) else Maps(**(maps or {}))
        self.map_arrays = self.maps.resolve(params.nx, params.ny, contact)
        check_maps(params, self.map_arrays)
        arrays = self.map_arrays or None
        self.fn = normal_forces(params, contact, arrays)
        # Refuse what cannot run (too many steps, too much memory) before anything is allocated.
        budget = check_budget(
            params,
            self.n_contact,
            static_time=map_static_time(params, self.fn, self.n_contact, arrays),
            mapped=bool(arrays),
        )
        n_free = contact.size - self.n_contact
        h = params.time_step
        self.sps = params.steps_per_sample

        self.fixed = params.duration is not None
        self.max_duration = budget.max_duration
        self.n_max = max(1, round(self.max_duration / h))
        self.kinetic_steps = max(1, round(params.kinetic_duration / h))
        self.n_end = self.n_max

        self.snap_steps = np.array(
            sorted({round(t / h) for t in params.snapshot_times if round(t / h) <= self.n_max}),
            dtype=np.int64,
        )
        n_slots = 2 + len(self.snap_steps)
        # Single precision: the fields are for maps and movies (7 significant digits, far below
        # what a plot resolves), and two float64 slots would be 112 of the ~400 B per block.
        self.snaps = np.zeros((n_slots, len(K.SNAPSHOT_FIELDS), params.nx, params.ny), np.float32)
        self.snap_time = np.full(n_slots, np.nan)
        n_rec = self.n_max // self.sps + 1
        self.rec = {name: np.full(n_rec, np.nan) for name in SERIES}

        self.state = state if state is not None else init_state(params, contact, arrays)
        self.istat = np.zeros(K.N_ISTAT, np.int64)
        self.istat[K.I_PEAK_STEP] = -1
        self.istat[K.I_FULL_STEP] = -1
        self.istat[K.I_N_SLIP] = int(np.count_nonzero(self.state.slipping))
        self.fstat = np.zeros(K.N_FSTAT)
        self.fstat[K.F_MU_PEAK] = -1.0

        if parallel is None:
            parallel = (contact.size >= PARALLEL_MIN_BLOCKS and not _SINGLE_THREADED) or (
                threads is not None and threads > 1
            )
        if threads is not None:
            # numba.config sets its attributes at import, unseen by type checkers
            top = numba.config.NUMBA_NUM_THREADS  # type: ignore[attr-defined]
            if isinstance(threads, bool) or not isinstance(threads, int) or not 1 <= threads <= top:
                raise ConfigError("threads", f"must be an integer in [1, {top}], got {threads!r}")
            numba.set_num_threads(threads)
        self.parallel = bool(parallel)
        self.kernel = K.kernels(self.parallel, friction_law(params).code)["advance"]
        self.constants = kernel_constants(
            params, n_contact=self.n_contact, n_free=n_free, event_skip=event_skip, sparse=sparse
        )
        self.material = material(params, arrays)
        self.wall_time = 0.0

    @property
    def step(self) -> int:
        """The step the state is at (time ``step * time_step``)."""
        return self.state.step

    @property
    def full_detachment_step(self) -> int | None:
        """The step at which every contact block had slipped at least once (full detachment),
        None before it."""
        n = int(self.istat[K.I_FULL_STEP])
        return n if n >= 0 else None

    @property
    def done(self) -> bool:
        """Whether the run has reached its end (or its statistics went non-finite)."""
        return self.state.step >= self.n_end or not math.isfinite(self.fstat[K.F_MU_LAST])

    def advance(self, n_stop: int) -> int:
        """Advance to step ``min(n_stop, end of run)`` (earlier at full detachment, where the end
        of the run is then fixed); return the step reached."""
        st = self.state
        stop = min(n_stop, self.n_end)
        if st.step >= stop:
            return st.step
        t0 = _time.perf_counter()
        good = safety_copy(self)
        st.step = self.kernel(*self.kernel_records(), st.step, stop)
        self.wall_time += _time.perf_counter() - t0
        problem = numerical_problem(st, self.params, self.fstat)
        if problem:
            bad_step = st.step
            restore_safety_copy(self, good)
            raise NumericalError(
                f"{problem} between t = {good['step'] * self.params.time_step:.6g} s and "
                f"t = {bad_step * self.params.time_step:.6g} s; the run is kept at the last good "
                f"state (t = {self.state.step * self.params.time_step:.6g} s). Likely cause: "
                f"{likely_cause(self.params)}",
                result=self.result(),
            )
        if not self.fixed and self.full_detachment_step is not None:
            self.n_end = min(self.n_max, self.full_detachment_step + self.kinetic_steps)
        return st.step

    def kernel_records(self) -> tuple[K.Constants, K.Contact, K.Material, K.BlockState, K.Records]:
        """The records over this run's arrays that its compiled step loop ``self.kernel`` takes,
        before the step numbers: ``run.kernel(*run.kernel_records(), n0, n_stop)`` advances the
        state from step n0 to at most n_stop and returns the step reached, with none of the
        checks of :meth:`advance`."""
        return (
            self.constants,
            K.Contact(self.contact, self.fn),
            self.material,
            block_state(self.state),
            K.Records(
                **self.rec,
                snap_steps=self.snap_steps,
                snaps=self.snaps,
                snap_time=self.snap_time,
                istat=self.istat,
                fstat=self.fstat,
            ),
        )

    def run(self, progress: bool = False, checkpoint_every: float | None = None, checkpoint_path=None):
        """Advance to the end of the run and return its :class:`~springblock.observe.result.Result`.

        With ``checkpoint_every`` [s of wall time] and ``checkpoint_path``, the whole run is saved
        (atomically) that often, so that :meth:`from_checkpoint` can resume it bit for bit.
        """
        h = self.params.time_step
        # Chunks of at most 2e7 block-steps or 2e4 steps: the progress bar stays alive and a
        # numerical failure loses little (the state at the start of a chunk is kept).
        chunk = max(64, min(20000, int(2e7 // self.contact.size)))
        bar = _progress_bar(self.n_end * h, progress)
        last = _time.perf_counter()
        q = self.params.quiet_step
        while not self.done:
            target = self.state.step + chunk
            # chunks end on the grid of the coarse quiet steps (steps n % q == 0), so that the
            # results do not depend on the chunk size (checkpoints resume bit for bit)
            self.advance(target - target % q)
            if bar is not None:
                bar.total = self.n_end * h
                bar.update(self.state.step * h - bar.n)
            if checkpoint_every is not None and _time.perf_counter() - last >= checkpoint_every:
                self.save_checkpoint(checkpoint_path)
                last = _time.perf_counter()
        if bar is not None:
            bar.close()
        return self.result()

    # ----- checkpoint and restart -----
    def checkpoint(self) -> dict:
        """Everything needed to continue this run bit for bit, as a dict of NumPy arrays: the
        state (positions, velocities, stick states, coefficients, random-generator counters),
        the time step reached, the recorded series, snapshots and running statistics."""
        return checkpoint_arrays(self)

    def save_checkpoint(self, path) -> None:
        """Write :meth:`checkpoint` and the parameters to ``path`` (.npz) atomically."""
        write_checkpoint(path, self.checkpoint(), self.params)

    @classmethod
    def from_checkpoint(cls, path, **kwargs) -> Run:
        """Resume a run saved by :meth:`save_checkpoint`; ``kwargs`` as for the constructor
        (``parallel``, ``threads``, ``event_skip``: none of them changes the results)."""
        params, contact, state, data = read_checkpoint(path)
        maps = checkpoint_maps(data)
        run = cls(params, contact, maps=maps, state=state, allow_no_contact=not contact.any(), **kwargs)
        restore_run_arrays(run, data, path)
        return run

    def result(self):
        """The :class:`~springblock.observe.result.Result` of the steps run so far."""
        from springblock.observe.result import Result

        h = self.params.time_step
        n = self.state.step
        n_samples = (n - 1) // self.sps + 1 if n > 0 else 0
        series = {k: v[:n_samples].copy() for k, v in self.rec.items()}
        series["time"] = np.arange(n_samples) * (self.sps * h)
        snapshots = {}
        labels = ["peak", "full_detachment"] + [f"t={s * h:.6g}s" for s in self.snap_steps]
        for slot, label in enumerate(labels):
            if math.isfinite(self.snap_time[slot]):
                snapshots[label] = (float(self.snap_time[slot]), self.snaps[slot].copy())
        istat, fstat = self.istat, self.fstat
        stats = {
            "steps": int(n),
            "steps_skipped": int(istat[K.I_N_SKIPPED]),
            "steps_quiet": int(istat[K.I_N_QUIET]),
            "peak_step": int(istat[K.I_PEAK_STEP]),
            "full_detachment_step": int(istat[K.I_FULL_STEP]),
            "kinetic_steps": int(istat[K.I_KIN_STEPS]),
            "mu_peak": float(fstat[K.F_MU_PEAK]),
            "mu_kinetic_sum": float(fstat[K.F_MU_KIN_SUM]),
            "wall_time": self.wall_time,
            "max_duration": self.max_duration,
            "finite": bool(math.isfinite(fstat[K.F_MU_LAST])),
            "parallel": self.parallel,
            "threads": int(numba.get_num_threads()) if self.parallel else 1,
        }
        attrs = {"maps": json.dumps(self.maps.fingerprint(), sort_keys=True)} if self.maps else {}
        return Result(
            params=self.params,
            contact=self.contact,
            maps=dict(self.map_arrays),
            attrs=attrs,
            series=series,
            snapshots=snapshots,
            stats=stats,
            final_state=self.state,
        )


def friction_law(params: Parameters) -> Law:
    """The kinetic friction law of the parameters (``hold_on_reversal``: docs/model.md section 3)."""
    return K.FRICTION_LAWS["hold_on_reversal" if params.hold_on_reversal else "literal"]


def kernel_constants(
    params: Parameters, *, n_contact: int, n_free: int, event_skip: bool, sparse: bool
) -> K.Constants:
    """The scalars of a run for the kernels: the parameters, the numbers of contact and
    non-contact blocks, and the switches of the event skip and the sparse mode. Each has one type
    whatever the parameters' (float, int or bool), so that the kernels are compiled once."""
    Vx, Vy = params.slider_direction
    V = params.slider_velocity
    damping = K.DAMPING_LAWS[params.damping_mode]
    gamma_m = params.damping * params.mass
    n_contact = max(n_contact, 1)
    return K.Constants(
        l=float(params.spacing),
        Vx=V * Vx,
        Vy=V * Vy,
        F_N=float(params.F_N),
        n_contact=n_contact,
        n_free=n_free,
        damping_law=damping.code,
        bond_damped=damping.function is not None,
        gamma_m=gamma_m,
        damping_pull=bool(params.neighbour_pull),
        redraw=bool(params.redraw_on_restick),
        seed=int(params.seed),
        h=float(params.time_step),
        event_skip=bool(event_skip),
        sparse_ok=bool(sparse),
        stop_at_full=params.duration is None,
        steps_per_sample=int(params.steps_per_sample),
        quiet_step=int(params.quiet_step),
        quiet_margin=float(params.quiet_margin),
        # quiet_settle times the mean static threshold (mu_s)_m F_n [N]
        settle_force=float(params.quiet_settle) * float(params.mu_s_mean) * float(params.F_N) / n_contact,
    )


def map_static_time(
    params: Parameters, fn: np.ndarray, n_contact: int, maps: dict[str, np.ndarray] | None
) -> float | None:
    """With maps, the time [s] the slowest contact block of mean threshold needs to detach under
    its bare shear spring, max of (mu_s)_m,i F_n,i / (K_s,i v), where it is longer than that of
    the scalar parameters (the default max_duration is five times it); None otherwise."""
    on = fn > 0
    if not maps or not on.any():
        return None
    mat = material(params, maps)
    slowest = np.max(np.asarray(mat.mu_s_mean)[on] * fn[on] / np.asarray(mat.K_s)[on])
    t = float(slowest) / params.slider_velocity
    scalar = params.static_time_estimate * fn.size / max(1, n_contact)
    return t if t > scalar * (1.0 + 1e-9) else None


def simulate(
    params: Parameters,
    contact=None,
    *,
    maps: Maps | dict | None = None,
    progress: bool = False,
    parallel: bool | None = None,
    threads: int | None = None,
    event_skip: bool = True,
):
    """Run the spring-block model and return a :class:`~springblock.observe.result.Result`.

    Parameters
    ----------
    params:
        Physical and numerical parameters (SI).
    contact:
        Boolean contact mask of shape (nx, ny); None for a smooth surface.
    maps:
        Parameters that vary from block to block (:class:`~springblock.model.maps.Maps`, or a
        dict of its keyword arguments): Young's modulus, density, the load share, the threshold
        distributions; None: the scalar parameters on every block (docs/howto/maps.md).
    progress:
        Show a progress bar (it appears only if the run lasts more than two seconds).
    parallel:
        Use the row-parallel kernel; default: for meshes of at least 250 000 blocks, or when
        ``threads`` is given.
    threads:
        Number of threads of the parallel kernel (default: Numba's, i.e. all cores).
    event_skip:
        Jump over intervals in which every block is stuck (exact; see docs/model.md).
    """
    return Run(params, contact, maps=maps, parallel=parallel, threads=threads, event_skip=event_skip).run(
        progress
    )


def _progress_bar(total: float, enabled: bool):
    if not enabled:
        return None
    from tqdm.auto import tqdm  # the notebook form in Jupyter, the terminal one elsewhere

    return tqdm(
        total=total,
        unit="s",
        unit_scale=True,
        delay=2.0,
        desc="simulated time",
        bar_format="{l_bar}{bar}| {n:.3g}/{total:.3g} s [{elapsed}<{remaining}]",
    )
