"""Compiled hot loops of the spring-block model (Numba). No I/O, no Python objects.

Arrays are indexed ``[i, j]`` (i along x, j along y), shape (nx, ny), displacements ``u = r - r0``
in metres, velocities in m/s, forces in newtons. The physics is that of ``docs/model.md``:

- spring from i to j, bond vector b = r0_j - r0_i, rest length |b|, stiffness k:
  F_ij = k (r_ij - |b|) (b + u_j - u_i) / r_ij, with r_ij - |b| computed as
  (2 b.du + du.du) / (r_ij + |b|) to avoid cancellation;
- shear spring F_s = K_s (V t - u);
- stuck contact block: held fixed, F_fr = -F_mot; slipping contact block:
  F_fr = -mu_d F_n v/|v| (direction of F_mot while v = 0); non-contact block: no friction;
- damping -gamma m v (absolute) or -gamma m sum_j (v_i - v_j) (relative);
- fixed-step RK4 over the blocks that move, stick/slip updated between steps.

Every reduction over blocks is made per row and then summed in row order, so results do not
depend on the number of threads.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from .rng import draw_pair

SQRT2 = math.sqrt(2.0)

# Indices into the snapshot planes (see engine.SNAPSHOT_FIELDS).
N_SNAP_PLANES = 7

# Layout of the small statistics arrays shared between calls of advance().
I_PEAK_STEP, I_FULL_STEP, I_KIN_STEPS, I_N_EVER, I_N_SLIP, I_N_SKIPPED, I_NEXT_SNAP = range(7)
F_MU_PEAK, F_MU_KIN_SUM, F_MU_LAST = range(3)


@nb.njit(inline="always", cache=True)
def _bond(dx, dy, bx, by, rest, k):
    """Force on a block from one spring; (dx, dy) = u_j - u_i, (bx, by) the rest bond vector."""
    rx = bx + dx
    ry = by + dy
    r = math.sqrt(rx * rx + ry * ry)
    stretch = (2.0 * (bx * dx + by * dy) + dx * dx + dy * dy) / (r + rest)
    s = k * stretch / r
    return s * rx, s * ry


@nb.njit(inline="always", cache=True)
def elastic_force(px, py, i, j, nx, ny, l, kax, kdg):
    """Sum of the 8 spring forces on block (i, j) for displacements (px, py)."""
    ld = l * SQRT2
    x0 = px[i, j]
    y0 = py[i, j]
    fx = 0.0
    fy = 0.0
    if i + 1 < nx:
        ax, ay = _bond(px[i + 1, j] - x0, py[i + 1, j] - y0, l, 0.0, l, kax)
        fx += ax
        fy += ay
        if j + 1 < ny:
            ax, ay = _bond(px[i + 1, j + 1] - x0, py[i + 1, j + 1] - y0, l, l, ld, kdg)
            fx += ax
            fy += ay
        if j > 0:
            ax, ay = _bond(px[i + 1, j - 1] - x0, py[i + 1, j - 1] - y0, l, -l, ld, kdg)
            fx += ax
            fy += ay
    if i > 0:
        ax, ay = _bond(px[i - 1, j] - x0, py[i - 1, j] - y0, -l, 0.0, l, kax)
        fx += ax
        fy += ay
        if j + 1 < ny:
            ax, ay = _bond(px[i - 1, j + 1] - x0, py[i - 1, j + 1] - y0, -l, l, ld, kdg)
            fx += ax
            fy += ay
        if j > 0:
            ax, ay = _bond(px[i - 1, j - 1] - x0, py[i - 1, j - 1] - y0, -l, -l, ld, kdg)
            fx += ax
            fy += ay
    if j + 1 < ny:
        ax, ay = _bond(px[i, j + 1] - x0, py[i, j + 1] - y0, 0.0, l, l, kax)
        fx += ax
        fy += ay
    if j > 0:
        ax, ay = _bond(px[i, j - 1] - x0, py[i, j - 1] - y0, 0.0, -l, l, kax)
        fx += ax
        fy += ay
    return fx, fy


@nb.njit(inline="always", cache=True)
def relative_damping_sum(qx, qy, i, j, nx, ny):
    """sum_j (v_i - v_j) over the existing 8 neighbours of (i, j)."""
    sx = 0.0
    sy = 0.0
    vx = qx[i, j]
    vy = qy[i, j]
    for di in (-1, 0, 1):
        for dj in (-1, 0, 1):
            if di == 0 and dj == 0:
                continue
            i2 = i + di
            j2 = j + dj
            if 0 <= i2 < nx and 0 <= j2 < ny:
                sx += vx - qx[i2, j2]
                sy += vy - qy[i2, j2]
    return sx, sy


@nb.njit(inline="always", cache=True)
def motor_force(fex, fey, ux, uy, t, Ks, Vx, Vy):
    """F_mot = F_el + K_s (V t - u). The one place this sum is formed, so that the event skip
    and the time step test thresholds with the same bits."""
    return fex + Ks * (Vx * t - ux), fey + Ks * (Vy * t - uy)


@nb.njit(inline="always", cache=True)
def _acceleration(px, py, qx, qy, i, j, t, nx, ny, l, kax, kdg, Ks, Vx, Vy, inv_m, gm,
                  relative, contact, fric):
    """Acceleration of a moving block at a stage; ``fric`` = mu_d F_n of the block."""
    fex, fey = elastic_force(px, py, i, j, nx, ny, l, kax, kdg)
    fmx, fmy = motor_force(fex, fey, px[i, j], py[i, j], t, Ks, Vx, Vy)
    return _acceleration_from_motor(fmx, fmy, qx, qy, i, j, nx, ny, inv_m, gm, relative, contact, fric)


@nb.njit(inline="always", cache=True)
def _acceleration_from_motor(fmx, fmy, qx, qy, i, j, nx, ny, inv_m, gm, relative, contact, fric):
    vx = qx[i, j]
    vy = qy[i, j]
    ax = fmx
    ay = fmy
    if contact:
        speed = math.sqrt(vx * vx + vy * vy)
        if speed > 0.0:
            ax -= fric * vx / speed
            ay -= fric * vy / speed
        else:
            fm = math.sqrt(fmx * fmx + fmy * fmy)
            if fm > 0.0:
                ax -= fric * fmx / fm
                ay -= fric * fmy / fm
    if relative:
        sx, sy = relative_damping_sum(qx, qy, i, j, nx, ny)
        ax -= gm * sx
        ay -= gm * sy
    else:
        ax -= gm * vx
        ay -= gm * vy
    return ax * inv_m, ay * inv_m


def _elastic_forces(ux, uy, l, kax, kdg, fx, fy):
    nx, ny = ux.shape
    for i in nb.prange(nx):
        for j in range(ny):
            fx[i, j], fy[i, j] = elastic_force(ux, uy, i, j, nx, ny, l, kax, kdg)


def _advance(
    # state (modified in place)
    ux, uy, vx, vy, slipping, ever, mu_s, mu_d, draws,
    # work arrays
    fmx, fmy, ax_, ay_, avx, avy, bx_, by_, bvx, bvy, dux, duy, dvx, dvy,
    row_f, row_i,
    # constant per-block data
    contact, fn,
    # constants
    l, kax, kdg, Ks, Vx, Vy, mass, gamma, relative, h, F_N, seed, redraw,
    ms_mean, ms_sd, md_mean, md_sd, n_contact, n_free, skip,
    # control
    n0, n_stop, stop_at_full, sps,
    # records
    rec_mu, rec_ffx, rec_ffy, rec_slx, rec_sly, rec_slip, rec_ever,
    snap_steps, snaps, snap_time, istat, fstat,
):
    """Advance the state from step ``n0`` to at most ``n_stop``; return the step reached.

    Records every ``sps`` steps into ``rec_*`` at index n // sps; copies the state into ``snaps``
    slot 0 at each new maximum of mu before full detachment (the static peak), slot 1 at full
    detachment, and slot 2 + k at step ``snap_steps[k]``. Returns early, after the step in which
    full detachment happens, when ``stop_at_full``.
    """
    nx, ny = ux.shape
    inv_m = 1.0 / mass
    gm = gamma * mass
    h2 = 0.5 * h
    h6 = h / 6.0
    n = n0
    while n < n_stop:
        t = n * h
        # ---- event skip: every block stuck, nothing moves, F_mot grows linearly in t ----
        if skip and n_free == 0 and istat[I_N_SLIP] == 0:
            n_next = n_stop
            ks = istat[I_NEXT_SNAP]
            if ks < snap_steps.shape[0] and snap_steps[ks] < n_next:
                n_next = snap_steps[ks]
            if n_next > n:
                n_cross = _first_crossing(ux, uy, mu_s, fn, contact, n, n_next, h, l, kax, kdg,
                                          Ks, Vx, Vy, fmx, fmy, row_i)
                if n_cross > n:
                    _skipped_observables(ux, uy, fmx, fmy, n, n_cross, h, Ks, Vx, Vy, F_N, n_contact,
                                         sps, rec_mu, rec_ffx, rec_ffy, rec_slx, rec_sly, rec_slip,
                                         rec_ever, snaps, snap_time, istat, fstat)
                    istat[I_N_SKIPPED] += n_cross - n
                    n = n_cross
                    continue
        # ---- pass 1: F_mot at the step start, detachment, friction totals, RK4 stage 1 ----
        for i in nb.prange(nx):
            sfx = 0.0
            sfy = 0.0
            ssx = 0.0
            ssy = 0.0
            nslip = 0
            never = 0
            for j in range(ny):
                fex, fey = elastic_force(ux, uy, i, j, nx, ny, l, kax, kdg)
                fsx = Ks * (Vx * t - ux[i, j])
                fsy = Ks * (Vy * t - uy[i, j])
                mx, my = motor_force(fex, fey, ux[i, j], uy[i, j], t, Ks, Vx, Vy)
                fmx[i, j] = mx
                fmy[i, j] = my
                ssx += fsx
                ssy += fsy
                c = contact[i, j]
                moving = True
                if c:
                    thr = mu_s[i, j] * fn[i, j]
                    if slipping[i, j] == 0 and mx * mx + my * my > thr * thr:
                        slipping[i, j] = 1
                        ever[i, j] = 1
                    if slipping[i, j]:
                        nslip += 1
                        fric = mu_d[i, j] * fn[i, j]
                        sp = math.sqrt(vx[i, j] ** 2 + vy[i, j] ** 2)
                        if sp > 0.0:
                            sfx -= fric * vx[i, j] / sp
                            sfy -= fric * vy[i, j] / sp
                        else:
                            fm = math.sqrt(mx * mx + my * my)
                            if fm > 0.0:
                                sfx -= fric * mx / fm
                                sfy -= fric * my / fm
                    else:
                        sfx -= mx
                        sfy -= my
                        moving = False
                    never += ever[i, j]
                if moving:
                    kax1, kay1 = _acceleration_from_motor(mx, my, vx, vy, i, j, nx, ny, inv_m, gm,
                                                          relative, c, mu_d[i, j] * fn[i, j])
                    kvx = vx[i, j]
                    kvy = vy[i, j]
                    dux[i, j] = kvx
                    duy[i, j] = kvy
                    dvx[i, j] = kax1
                    dvy[i, j] = kay1
                    ax_[i, j] = ux[i, j] + h2 * kvx
                    ay_[i, j] = uy[i, j] + h2 * kvy
                    avx[i, j] = vx[i, j] + h2 * kax1
                    avy[i, j] = vy[i, j] + h2 * kay1
                else:
                    ax_[i, j] = ux[i, j]
                    ay_[i, j] = uy[i, j]
                    avx[i, j] = 0.0
                    avy[i, j] = 0.0
            row_f[i, 0] = sfx
            row_f[i, 1] = sfy
            row_f[i, 2] = ssx
            row_f[i, 3] = ssy
            row_i[i, 0] = nslip
            row_i[i, 1] = never
        # ---- observables at t (row sums in a fixed order) ----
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
        mu = math.sqrt(ffx * ffx + ffy * ffy) / F_N
        fstat[F_MU_LAST] = mu
        full_now = False
        if istat[I_FULL_STEP] < 0:
            if mu > fstat[F_MU_PEAK]:
                fstat[F_MU_PEAK] = mu
                istat[I_PEAK_STEP] = n
                _snapshot(snaps, 0, snap_time, t, ux, uy, vx, vy, fmx, fmy, slipping)
            if never == n_contact:
                istat[I_FULL_STEP] = n
                full_now = True
                _snapshot(snaps, 1, snap_time, t, ux, uy, vx, vy, fmx, fmy, slipping)
        if istat[I_FULL_STEP] >= 0:
            fstat[F_MU_KIN_SUM] += mu
            istat[I_KIN_STEPS] += 1
        ks = istat[I_NEXT_SNAP]
        while ks < snap_steps.shape[0] and snap_steps[ks] <= n:
            if snap_steps[ks] == n:
                _snapshot(snaps, 2 + ks, snap_time, t, ux, uy, vx, vy, fmx, fmy, slipping)
            ks += 1
        istat[I_NEXT_SNAP] = ks
        if n % sps == 0:
            k = n // sps
            rec_mu[k] = mu
            rec_ffx[k] = ffx
            rec_ffy[k] = ffy
            rec_slx[k] = -ssx  # force on the slider: minus the pull of its springs on the blocks
            rec_sly[k] = -ssy
            rec_slip[k] = nslip / n_contact
            rec_ever[k] = never / n_contact
        # ---- passes 2-4: the remaining RK4 stages over the moving blocks ----
        th = t + h2
        for i in nb.prange(nx):
            for j in range(ny):
                if contact[i, j] and slipping[i, j] == 0:
                    bx_[i, j] = ux[i, j]
                    by_[i, j] = uy[i, j]
                    bvx[i, j] = 0.0
                    bvy[i, j] = 0.0
                else:
                    k2x, k2y = _acceleration(ax_, ay_, avx, avy, i, j, th, nx, ny, l, kax, kdg, Ks,
                                             Vx, Vy, inv_m, gm, relative, contact[i, j],
                                             mu_d[i, j] * fn[i, j])
                    dux[i, j] += 2.0 * avx[i, j]
                    duy[i, j] += 2.0 * avy[i, j]
                    dvx[i, j] += 2.0 * k2x
                    dvy[i, j] += 2.0 * k2y
                    bx_[i, j] = ux[i, j] + h2 * avx[i, j]
                    by_[i, j] = uy[i, j] + h2 * avy[i, j]
                    bvx[i, j] = vx[i, j] + h2 * k2x
                    bvy[i, j] = vy[i, j] + h2 * k2y
        for i in nb.prange(nx):
            for j in range(ny):
                if not (contact[i, j] and slipping[i, j] == 0):
                    k3x, k3y = _acceleration(bx_, by_, bvx, bvy, i, j, th, nx, ny, l, kax, kdg, Ks,
                                             Vx, Vy, inv_m, gm, relative, contact[i, j],
                                             mu_d[i, j] * fn[i, j])
                    dux[i, j] += 2.0 * bvx[i, j]
                    duy[i, j] += 2.0 * bvy[i, j]
                    dvx[i, j] += 2.0 * k3x
                    dvy[i, j] += 2.0 * k3y
                    # stage 4 point goes into the A buffers (stuck blocks there still hold u, 0)
                    ax_[i, j] = ux[i, j] + h * bvx[i, j]
                    ay_[i, j] = uy[i, j] + h * bvy[i, j]
                    avx[i, j] = vx[i, j] + h * k3x
                    avy[i, j] = vy[i, j] + h * k3y
        t1 = t + h
        for i in nb.prange(nx):
            nslip = 0
            for j in range(ny):
                c = contact[i, j]
                if not (c and slipping[i, j] == 0):
                    k4x, k4y = _acceleration(ax_, ay_, avx, avy, i, j, t1, nx, ny, l, kax, kdg, Ks,
                                             Vx, Vy, inv_m, gm, relative, c, mu_d[i, j] * fn[i, j])
                    vox = vx[i, j]
                    voy = vy[i, j]
                    ux[i, j] += h6 * (dux[i, j] + avx[i, j])
                    uy[i, j] += h6 * (duy[i, j] + avy[i, j])
                    vnx = vox + h6 * (dvx[i, j] + k4x)
                    vny = voy + h6 * (dvy[i, j] + k4y)
                    if c:
                        # re-stick when the velocity turns by 90 degrees or more within the step;
                        # a block that has just detached (v_old = 0) is not tested
                        if (vox != 0.0 or voy != 0.0) and vnx * vox + vny * voy <= 0.0:
                            vnx = 0.0
                            vny = 0.0
                            slipping[i, j] = 0
                            if redraw:
                                d = draws[i, j] + 1
                                draws[i, j] = d
                                mu_s[i, j], mu_d[i, j] = draw_pair(seed, i * ny + j, d, ms_mean,
                                                                   ms_sd, md_mean, md_sd)
                        else:
                            nslip += 1
                    vx[i, j] = vnx
                    vy[i, j] = vny
            row_i[i, 0] = nslip
        nslip = 0
        for i in range(nx):
            nslip += row_i[i, 0]
        istat[I_N_SLIP] = nslip
        n += 1
        if full_now and stop_at_full:
            break
    return n


def _snapshot_impl(snaps, slot, snap_time, t, ux, uy, vx, vy, fmx, fmy, slipping):
    snap_time[slot] = t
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


def _first_crossing_impl(ux, uy, mu_s, fn, contact, n, n_max, h, l, kax, kdg, Ks, Vx, Vy, fex, fey,
                         row_i):
    """First step in [n, n_max] at which a stuck block's |F_mot| exceeds mu_s F_n, all blocks
    frozen. Stores the (frozen) elastic forces in fex, fey. Exact: the candidate step from the
    quadratic |a + b t|^2 = thr^2 is checked with the same arithmetic as the time step."""
    nx, ny = ux.shape
    for i in nb.prange(nx):
        best = n_max
        for j in range(ny):
            ex, ey = elastic_force(ux, uy, i, j, nx, ny, l, kax, kdg)
            fex[i, j] = ex
            fey[i, j] = ey
            if not contact[i, j]:
                continue
            thr = mu_s[i, j] * fn[i, j]
            # F_mot(t) = a + b t
            a_x = ex - Ks * ux[i, j]
            a_y = ey - Ks * uy[i, j]
            b_x = Ks * Vx
            b_y = Ks * Vy
            bb = b_x * b_x + b_y * b_y
            ab = a_x * b_x + a_y * b_y
            aa = a_x * a_x + a_y * a_y
            disc = ab * ab - bb * (aa - thr * thr)
            if bb == 0.0 or disc < 0.0:
                k = n_max
            else:
                tc = (-ab + math.sqrt(disc)) / bb
                kf = tc / h - 2.0
                if kf <= n:
                    k = n
                elif kf >= n_max:
                    k = n_max
                else:
                    k = int(kf)
            # walk forward with the exact test of the time step
            while k < best:
                mx, my = motor_force(ex, ey, ux[i, j], uy[i, j], k * h, Ks, Vx, Vy)
                if mx * mx + my * my > thr * thr:
                    break
                k += 1
            if k < best:
                best = k
        row_i[i, 0] = best
    best = n_max
    for i in range(nx):
        if row_i[i, 0] < best:
            best = row_i[i, 0]
    return best


def _skipped_observables(ux, uy, fex, fey, n0, n1, h, Ks, Vx, Vy, F_N, n_contact, sps,
                         rec_mu, rec_ffx, rec_ffy, rec_slx, rec_sly, rec_slip, rec_ever,
                         snaps, snap_time, istat, fstat):
    """Observables of the steps n0..n1-1 skipped with every block stuck: F_fr = -sum F_mot(t) is
    linear in t, so each step costs O(1)."""
    nx, ny = ux.shape
    sex = 0.0
    sey = 0.0
    sux = 0.0
    suy = 0.0
    for i in range(nx):
        for j in range(ny):
            sex += fex[i, j]
            sey += fey[i, j]
            sux += ux[i, j]
            suy += uy[i, j]
    nb_ = nx * ny
    frac_ever = istat[I_N_EVER] / n_contact
    peak_in_skip = -1
    for n in range(n0, n1):
        t = n * h
        ssx = Ks * (nb_ * Vx * t - sux)
        ssy = Ks * (nb_ * Vy * t - suy)
        ffx = -(sex + ssx)
        ffy = -(sey + ssy)
        mu = math.sqrt(ffx * ffx + ffy * ffy) / F_N
        if istat[I_FULL_STEP] < 0:
            if mu > fstat[F_MU_PEAK]:
                fstat[F_MU_PEAK] = mu
                istat[I_PEAK_STEP] = n
                peak_in_skip = n
        else:
            fstat[F_MU_KIN_SUM] += mu
            istat[I_KIN_STEPS] += 1
        if n % sps == 0:
            k = n // sps
            rec_mu[k] = mu
            rec_ffx[k] = ffx
            rec_ffy[k] = ffy
            rec_slx[k] = -ssx
            rec_sly[k] = -ssy
            rec_slip[k] = 0.0
            rec_ever[k] = frac_ever
        fstat[F_MU_LAST] = mu
    if peak_in_skip >= 0:
        t = peak_in_skip * h
        snap_time[0] = t
        for i in range(nx):
            for j in range(ny):
                mx, my = motor_force(fex[i, j], fey[i, j], ux[i, j], uy[i, j], t, Ks, Vx, Vy)
                snaps[0, 0, i, j] = ux[i, j]
                snaps[0, 1, i, j] = uy[i, j]
                snaps[0, 2, i, j] = 0.0
                snaps[0, 3, i, j] = 0.0
                snaps[0, 4, i, j] = mx
                snaps[0, 5, i, j] = my
                snaps[0, 6, i, j] = 0.0


def _build(parallel: bool):
    suffix = "_parallel" if parallel else "_serial"
    jit = nb.njit(parallel=parallel, cache=True, fastmath=False, nogil=True)
    g = {
        "_snapshot": jit(_variant(_snapshot_impl, {}, suffix)),
        "_first_crossing": jit(_variant(_first_crossing_impl, {}, suffix)),
        "_skipped_observables": nb.njit(cache=True, nogil=True)(_skipped_observables),
    }
    return {
        "advance": jit(_variant(_advance, g, suffix)),
        "elastic_forces": jit(_variant(_elastic_forces, {}, suffix)),
    }


def _variant(func, extra_globals, suffix):
    """A copy of ``func`` that sees ``extra_globals`` and has its own name: the same source
    compiles once serial and once parallel, and the two never share a Numba cache entry."""
    import types

    g = dict(func.__globals__)
    g.update(extra_globals)
    f = types.FunctionType(func.__code__, g, func.__name__ + suffix, func.__defaults__, func.__closure__)
    f.__qualname__ = func.__qualname__ + suffix
    f.__module__ = func.__module__
    return f


_KERNELS: dict[bool, dict] = {}


def kernels(parallel: bool) -> dict:
    """The compiled kernels, parallel over rows or serial (compiled on first use, cached on disk)."""
    if parallel not in _KERNELS:
        _KERNELS[parallel] = _build(parallel)
    return _KERNELS[parallel]


def elastic_forces(ux: np.ndarray, uy: np.ndarray, l: float, K_int: float) -> tuple[np.ndarray, np.ndarray]:
    """Elastic force on every block [N] for displacements (ux, uy) [m] of an l-spaced mesh."""
    ux = np.ascontiguousarray(ux, dtype=float)
    uy = np.ascontiguousarray(uy, dtype=float)
    fx = np.empty_like(ux)
    fy = np.empty_like(uy)
    kernels(False)["elastic_forces"](ux, uy, float(l), float(K_int), 0.5 * float(K_int), fx, fy)
    return fx, fy
