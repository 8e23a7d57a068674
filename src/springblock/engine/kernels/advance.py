"""The step loop (docs/model.md section 5): :func:`advance` takes a run's state from one step to a
later one, choosing for each step the exact event skip, the sparse or the dense RK4 step, and
records the observables (section 6) on the way.

The records are unpacked once, before the loop: inside it every array is a local variable.
Reading an array from a record, or handing it to a function that Numba inlines, takes a reference
to it, two atomic operations (measured: 15 % of a step on an 8 x 8 mesh when the dense step read
its arrays from a record).
"""

from __future__ import annotations

import math

import numba as nb

from springblock.engine.kernels.damping import damping_bonds
from springblock.engine.kernels.quiet import (
    interpolated_observables,
    quiet_check,
    quiet_size,
    quiet_start,
    row_totals,
    save_state,
)
from springblock.engine.kernels.records import (
    F_MU_KIN_SUM,
    F_MU_LAST,
    F_MU_PEAK,
    FULL_SLOT,
    I_FULL_STEP,
    I_KIN_STEPS,
    I_N_EVER,
    I_N_QUIET,
    I_N_SKIPPED,
    I_N_SLIP,
    I_NEXT_SNAP,
    I_PEAK_STEP,
    PEAK_SLOT,
    work_arrays,
)
from springblock.engine.kernels.rk4 import (
    accelerations,
    accelerations_from_motor,
    finish,
    rk_first,
    rk_stage,
    step_start,
    step_start_serial,
)
from springblock.engine.kernels.skip import first_crossing, first_crossing_serial, skipped_observables
from springblock.engine.kernels.sparse import finish_list, sparse_after, sparse_rk4
from springblock.engine.kernels.springs import bonds, elastic_field


def snapshot(rec, slot, t, st, fmx, fmy):
    """Pass: copy the state and F_mot at time ``t`` into snapshot ``slot`` of ``rec`` (planes in
    the order of ``records.SNAPSHOT_FIELDS``)."""
    snaps = rec.snaps
    rec.snap_time[slot] = t
    ux, uy, vx, vy, slipping = st.ux, st.uy, st.vx, st.vy, st.slipping
    nx, ny = ux.shape
    for i in nb.prange(nx):
        for j in range(ny):
            snaps[slot, 0, i, j] = ux[i, j]
            snaps[slot, 1, i, j] = uy[i, j]
            snaps[slot, 2, i, j] = vx[i, j]
            snaps[slot, 3, i, j] = vy[i, j]
            snaps[slot, 4, i, j] = fmx[i, j]
            snaps[slot, 5, i, j] = fmy[i, j]
            snaps[slot, 6, i, j] = slipping[i, j]


def dense_rk4(c, t, dt, mat, st, contact, thr, fric, fmx, fmy, moving, B, D, S, row_i):
    """The dense RK4 step of length ``dt`` from time ``t``: the four stages over the whole mesh
    (rk4.py), the stage points alternating between the buffers a and b, then the new state;
    F_mot at the step start is (fmx, fmy) and ``moving`` says which blocks move. Returns the
    number of contact blocks still slipping. The arrays are those of ``advance``, ``mat`` its
    :class:`~.records.Material`; ``S`` holds its stage arrays (kx, ky, dux, duy, dvx, dvy, pax,
    pay, qax, qay, pbx, pby, qbx, qby)."""
    ux, uy, vx, vy, slipping, ever, mu_s, mu_d, draws = st
    mask, fn = contact
    kx, ky, dux, duy, dvx, dvy, pax, pay, qax, qay, pbx, pby, qbx, qby = S
    l = c.l
    kb = (mat.k_e, mat.k_n, mat.k_d, mat.k_a)
    law, gm = c.damping_law, c.gamma_m
    nx = ux.shape[0]
    h2 = 0.5 * dt
    h6 = dt / 6.0
    if c.bond_damped:
        damping_bonds(law, vx, vy, gm, *D)
    accelerations_from_motor(fmx, fmy, vx, vy, D, c, mat, fric, moving, kx, ky)
    rk_first(vx, kx, ux, vx, dux, dvx, h2, pax, qax, moving)
    rk_first(vy, ky, uy, vy, duy, dvy, h2, pay, qay, moving)
    th = t + h2
    bonds(pax, pay, l, kb, *B)
    if c.bond_damped:
        damping_bonds(law, qax, qay, gm, *D)
    accelerations(pax, pay, qax, qay, vx, vy, th, B, D, c, mat, fric, moving, kx, ky)
    rk_stage(qax, kx, ux, vx, dux, dvx, 2.0, h2, pbx, qbx, moving)
    rk_stage(qay, ky, uy, vy, duy, dvy, 2.0, h2, pby, qby, moving)
    bonds(pbx, pby, l, kb, *B)
    if c.bond_damped:
        damping_bonds(law, qbx, qby, gm, *D)
    accelerations(pbx, pby, qbx, qby, vx, vy, th, B, D, c, mat, fric, moving, kx, ky)
    rk_stage(qbx, kx, ux, vx, dux, dvx, 2.0, dt, pax, qax, moving)
    rk_stage(qby, ky, uy, vy, duy, dvy, 2.0, dt, pay, qay, moving)
    bonds(pax, pay, l, kb, *B)
    if c.bond_damped:
        damping_bonds(law, qax, qay, gm, *D)
    accelerations(pax, pay, qax, qay, vx, vy, t + dt, B, D, c, mat, fric, moving, kx, ky)
    # fmt: off
    finish(
        ux, uy, vx, vy, slipping, draws, mu_s, mu_d, dux, duy, dvx, dvy, qax, qay, kx, ky,
        h6, c, mat, mask, fn, thr, fric, moving, row_i,
    )
    # fmt: on
    nslip = 0
    for i in range(nx):
        nslip += row_i[i, 0]
    return nslip


def advance(c, contact, mat, st, rec, n0, n_stop):
    """Advance the state ``st`` from step ``n0`` to at most ``n_stop``; return the step reached.

    ``c``, ``contact``, ``mat``, ``st`` and ``rec`` are the :class:`~.records.Constants`,
    :class:`~.records.Contact`, :class:`~.records.Material`, :class:`~.records.BlockState` and
    :class:`~.records.Records` of the run (``mat`` of floats: the kernels of a uniform mesh; of
    arrays: those of a mesh with maps). Records every ``c.steps_per_sample`` steps into the
    series of ``rec`` at index n // steps_per_sample; copies the state into snapshot slot 0 at
    each new maximum of mu before full detachment (the static peak), slot 1 at full detachment,
    and slot 2 + k at step ``rec.snap_steps[k]``. Returns early, after the step in which full
    detachment happens, when ``c.stop_at_full``.
    """
    ux, uy, vx, vy, slipping, ever, mu_s, mu_d, draws = st
    mask, fn = contact
    istat, fstat, snap_steps = rec.istat, rec.fstat, rec.snap_steps
    l, h, sps = c.l, c.h, c.steps_per_sample
    kb = (mat.k_e, mat.k_n, mat.k_d, mat.k_a)
    K_s, drag = mat.K_s, mat.drag
    nx, ny = ux.shape
    q = c.quiet_step
    # coarse steps wait until the transient of the last event has decayed to this force [N]
    settle_force = c.settle_force
    # work arrays (records.Work): allocated per call (a call covers many steps)
    # fmt: off
    (
        B, D, thr, fric, fmx, fmy, kx, ky, dux, duy, dvx, dvy, pax, pay, qax, qay, pbx, pby, qbx, qby,
        moving, fel_x, fel_y, mi, mj, row_f, row_i, saved,
    ) = work_arrays(c, contact, st)
    # fmt: on
    sux, suy, svx, svy = saved
    S = (kx, ky, dux, duy, dvx, dvy, pax, pay, qax, qay, pbx, pby, qbx, qby)
    in_sparse = False
    b_fresh = False  # B holds the bonds of the current state (after a coarse quiet step)
    n = n0
    while n < n_stop:
        t = n * h
        # ---- event skip: every block stuck, nothing moves, F_mot grows linearly in t ----
        if c.event_skip and c.n_free == 0 and istat[I_N_SLIP] == 0:
            n_next = n_stop
            ks = istat[I_NEXT_SNAP]
            if ks < snap_steps.shape[0] and snap_steps[ks] < n_next:
                n_next = snap_steps[ks]
            if n_next > n:
                if in_sparse:
                    # the elastic forces are up to date already; one thread is enough
                    fmx[:, :] = fel_x
                    fmy[:, :] = fel_y
                    n_cross = first_crossing_serial(ux, uy, thr, mask, n, n_next, c, K_s, fmx, fmy, row_i)
                else:
                    elastic_field(ux, uy, l, kb, fmx, fmy, B)
                    n_cross = first_crossing(ux, uy, thr, mask, n, n_next, c, K_s, fmx, fmy, row_i)
                if n_cross > n:
                    skipped_observables(c, mat, st, fmx, fmy, n, n_cross, rec)
                    istat[I_N_SKIPPED] += n_cross - n
                    n = n_cross
                    continue
        # ---- mode: sparse while few blocks move (1 in 16 or fewer), dense otherwise ----
        if c.sparse_ok and (istat[I_N_SLIP] + c.n_free) * 16 <= nx * ny:
            if not in_sparse:
                elastic_field(ux, uy, l, kb, fel_x, fel_y, B)
                pax[:, :] = ux
                pbx[:, :] = ux
                pay[:, :] = uy
                pby[:, :] = uy
                qax[:, :] = vx
                qbx[:, :] = vx
                qay[:, :] = vy
                qby[:, :] = vy
                in_sparse = True
        else:
            in_sparse = False
        # ---- step start: F_mot, detachment, friction totals ----
        if in_sparse:
            # a step of a few moving blocks is too short to share among threads
            step_start_serial(
                ux,
                uy,
                vx,
                vy,
                slipping,
                ever,
                t,
                B,
                D,
                fel_x,
                fel_y,
                True,
                c,
                K_s,
                mask,
                thr,
                fric,
                fmx,
                fmy,
                moving,
                row_f,
                row_i,
            )
        else:
            if not b_fresh:
                bonds(ux, uy, l, kb, *B)
            b_fresh = False
            if c.damping_pull:  # the damping bonds of the step start, for the stuck blocks' pull
                damping_bonds(c.damping_law, vx, vy, c.gamma_m, *D)
            step_start(
                ux,
                uy,
                vx,
                vy,
                slipping,
                ever,
                t,
                B,
                D,
                fel_x,
                fel_y,
                False,
                c,
                K_s,
                mask,
                thr,
                fric,
                fmx,
                fmy,
                moving,
                row_f,
                row_i,
            )
        # ---- observables at t (docs/model.md section 6), summed over rows in row order ----
        ffx = 0.0
        ffy = 0.0
        ssx = 0.0
        ssy = 0.0
        nslip = 0
        never = 0
        for i in range(nx):
            ffx += row_f[i, 0]
            ffy += row_f[i, 1]
            ssx += row_f[i, 2]
            ssy += row_f[i, 3]
            nslip += row_i[i, 0]
            never += row_i[i, 1]
        istat[I_N_SLIP] = nslip
        istat[I_N_EVER] = never
        mu = math.sqrt(ffx * ffx + ffy * ffy) / c.F_N
        fstat[F_MU_LAST] = mu
        full_now = False
        if istat[I_FULL_STEP] < 0:
            if mu > fstat[F_MU_PEAK]:
                fstat[F_MU_PEAK] = mu
                istat[I_PEAK_STEP] = n
                snapshot(rec, PEAK_SLOT, t, st, fmx, fmy)
            if never == c.n_contact:
                istat[I_FULL_STEP] = n
                full_now = True
                snapshot(rec, FULL_SLOT, t, st, fmx, fmy)
        if istat[I_FULL_STEP] >= 0:
            fstat[F_MU_KIN_SUM] += mu
            istat[I_KIN_STEPS] += 1
        ks = istat[I_NEXT_SNAP]
        while ks < snap_steps.shape[0] and snap_steps[ks] <= n:
            if snap_steps[ks] == n:
                snapshot(rec, 2 + ks, t, st, fmx, fmy)
            ks += 1
        istat[I_NEXT_SNAP] = ks
        if n % sps == 0:
            k = n // sps
            rec.mu[k] = mu
            rec.ffx[k] = ffx
            rec.ffy[k] = ffy
            rec.slx[k] = -ssx  # force on the slider: minus the pull of its springs on the blocks
            rec.sly[k] = -ssy
            rec.slip[k] = nslip / c.n_contact
            rec.ever[k] = never / c.n_contact
        # ---- RK4 over the moving blocks; stuck blocks stay where they are ----
        if in_sparse:
            nm = 0
            for i in range(nx):
                for j in range(ny):
                    if moving[i, j]:
                        mi[nm] = i
                        mj[nm] = j
                        nm += 1
            # fmt: off
            sparse_rk4(
                mi, mj, nm, c, mat, t, ux, uy, vx, vy, fmx, fmy, fric, moving, kx, ky,
                dux, duy, dvx, dvy, pax, pay, qax, qay, pbx, pby, qbx, qby,
            )
            istat[I_N_SLIP] = finish_list(
                mi, mj, nm, c, mat, ux, uy, vx, vy, slipping, draws, mu_s, mu_d,
                dux, duy, dvx, dvy, qax, qay, kx, ky, mask, fn, thr, fric,
            )
            # fmt: on
            sparse_after(
                mi, mj, nm, c, kb, ux, uy, vx, vy, pax, pay, qax, qay, pbx, pby, qbx, qby, fel_x, fel_y
            )
        else:
            # quiet stepping (quiet.py): the coarse step qs, q or q / 2^k, chosen from the
            # transient left by the last event (0: none here)
            qs = 0
            if q > 1 and nslip == 0:
                near, unbalance = quiet_start(fmx, fmy, vx, vy, mask, thr, c.quiet_margin, drag, row_f, row_i)
                if near == 0:
                    qs = quiet_size(q, n, n_stop, unbalance, settle_force, snap_steps, ks)
            if qs > 1:
                # one RK4 step of qs h from a saved state; back to h where a contact block comes
                # near its threshold at its end
                save_state(ux, uy, vx, vy, sux, suy, svx, svy)
                dense_rk4(c, t, qs * h, mat, st, contact, thr, fric, fmx, fmy, moving, B, D, S, row_i)
                bonds(ux, uy, l, kb, *B)
                if quiet_check(ux, uy, (n + qs) * h, B, c, K_s, mask, thr, c.quiet_margin, row_f, row_i) == 0:
                    b = row_totals(row_f)
                    interpolated_observables(c, rec, n, n + qs, (ffx, ffy, ssx, ssy), b)
                    istat[I_N_SLIP] = 0
                    istat[I_N_QUIET] += qs
                    b_fresh = True
                    n += qs
                    continue
                save_state(sux, suy, svx, svy, ux, uy, vx, vy)
            nslip = dense_rk4(c, t, h, mat, st, contact, thr, fric, fmx, fmy, moving, B, D, S, row_i)
            istat[I_N_SLIP] = nslip
        n += 1
        if full_now and c.stop_at_full:
            break
    return n
