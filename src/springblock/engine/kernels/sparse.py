"""The sparse mode of the step (docs/model.md section 5.4): RK4 for the few blocks that move, one
by one, each from its 8 bonds.

When few blocks move (the sliding phase of a smooth surface: well under 1 % of the blocks slip at
any time), the stages are computed for the moving blocks only, and the elastic force of the
others is kept in an array, updated around the blocks that moved. Every force is formed with the
same operations in the same order as in the bond arrays, so both modes give the same bits; the
mode only changes the cost.

Invariant in sparse mode: the stage buffers hold the state (u, and v = 0) for every block that is
not moving. A sparse step (``advance.advance``) lists the moving blocks, then runs
:func:`sparse_rk4`, :func:`finish_list` and :func:`sparse_after`.
"""

from __future__ import annotations

import numba as nb

from springblock.engine.kernels.damping import block_damping
from springblock.engine.kernels.friction import acceleration, restick
from springblock.engine.kernels.material import at
from springblock.engine.kernels.options import INLINE, JIT
from springblock.engine.kernels.rk4 import RESTUCK, SLIDING, rk_final
from springblock.engine.kernels.springs import block_elastic, motor_force


@nb.njit(**INLINE)
def sparse_force(px, py, qx, qy, i, j, t, nx, ny, c, kb, K_s):
    """(F, F_mot) of block (i, j) at a stage: the forces of ``rk4.accelerations``, for one block;
    ``kb`` the bond stiffnesses and ``K_s`` the shear springs' (``Material``)."""
    ex, ey = block_elastic(px, py, i, j, nx, ny, c.l, kb)
    mx, my = motor_force(ex, ey, px[i, j], py[i, j], t, at(K_s, i, j), c.Vx, c.Vy)
    fx = mx
    fy = my
    if c.bond_damped:
        dx, dy = block_damping(c.damping_law, qx, qy, i, j, nx, ny, c.gamma_m)
        fx += dx
        fy += dy
    # F_mot, or the total force when the damping pull counts (the direction of friction at rest)
    return fx, fy, (fx if c.damping_pull else mx), (fy if c.damping_pull else my)


def sparse_rk4(
    mi,
    mj,
    nm,
    c,
    mat,
    t,
    ux,
    uy,
    vx,
    vy,
    fmx,
    fmy,
    fric,
    moving,
    kx,
    ky,
    dux,
    duy,
    dvx,
    dvy,
    pax,
    pay,
    qax,
    qay,
    pbx,
    pby,
    qbx,
    qby,
):
    """The four RK4 stages for the ``nm`` moving blocks (mi[k], mj[k]); the same operations as
    the dense passes, block by block. Leaves the stage-4 point in the buffers (pax, qax) and its
    accelerations in (kx, ky); the names are those of :class:`~.records.Work`, ``mat`` is the
    :class:`~.records.Material`. Compiled by ``build.py`` (serial, once per friction law)."""
    drag, inv_m, K_s = mat.drag, mat.inv_m, mat.K_s
    kb = (mat.k_e, mat.k_n, mat.k_d, mat.k_a)
    nx, ny = ux.shape
    h = c.h
    h2 = 0.5 * h
    # stage 1, from the F_mot of the step start
    for k in range(nm):
        i = mi[k]
        j = mj[k]
        mx = fmx[i, j]
        my = fmy[i, j]
        fx = mx
        fy = my
        if c.bond_damped:
            dx, dy = block_damping(c.damping_law, vx, vy, i, j, nx, ny, c.gamma_m)
            fx += dx
            fy += dy
        kx[i, j], ky[i, j] = acceleration(
            fx,
            fy,
            fx if c.damping_pull else mx,
            fy if c.damping_pull else my,
            vx[i, j],
            vy[i, j],
            vx[i, j],
            vy[i, j],
            at(drag, i, j),
            at(inv_m, i, j),
            fric[i, j],
            moving[i, j],
        )
    for k in range(nm):
        i = mi[k]
        j = mj[k]
        kv = vx[i, j]
        dux[i, j] = kv
        dvx[i, j] = kx[i, j]
        pax[i, j] = ux[i, j] + h2 * kv
        qax[i, j] = vx[i, j] + h2 * kx[i, j]
        kv = vy[i, j]
        duy[i, j] = kv
        dvy[i, j] = ky[i, j]
        pay[i, j] = uy[i, j] + h2 * kv
        qay[i, j] = vy[i, j] + h2 * ky[i, j]
    # stages 2 and 3: accelerations at one buffer, next stage point into the other
    for stage in range(2):
        dt = h2 if stage == 0 else h
        for k in range(nm):
            i = mi[k]
            j = mj[k]
            if stage == 0:
                fx, fy, mx, my = sparse_force(pax, pay, qax, qay, i, j, t + h2, nx, ny, c, kb, K_s)
                sx = qax[i, j]
                sy = qay[i, j]
            else:
                fx, fy, mx, my = sparse_force(pbx, pby, qbx, qby, i, j, t + h2, nx, ny, c, kb, K_s)
                sx = qbx[i, j]
                sy = qby[i, j]
            kx[i, j], ky[i, j] = acceleration(
                fx,
                fy,
                mx,
                my,
                sx,
                sy,
                vx[i, j],
                vy[i, j],
                at(drag, i, j),
                at(inv_m, i, j),
                fric[i, j],
                moving[i, j],
            )
        for k in range(nm):
            i = mi[k]
            j = mj[k]
            if stage == 0:
                kvx = qax[i, j]
                kvy = qay[i, j]
            else:
                kvx = qbx[i, j]
                kvy = qby[i, j]
            dux[i, j] += 2.0 * kvx
            dvx[i, j] += 2.0 * kx[i, j]
            duy[i, j] += 2.0 * kvy
            dvy[i, j] += 2.0 * ky[i, j]
            if stage == 0:
                pbx[i, j] = ux[i, j] + dt * kvx
                qbx[i, j] = vx[i, j] + dt * kx[i, j]
                pby[i, j] = uy[i, j] + dt * kvy
                qby[i, j] = vy[i, j] + dt * ky[i, j]
            else:
                pax[i, j] = ux[i, j] + dt * kvx
                qax[i, j] = vx[i, j] + dt * kx[i, j]
                pay[i, j] = uy[i, j] + dt * kvy
                qay[i, j] = vy[i, j] + dt * ky[i, j]
    # stage 4 accelerations (the state update is finish_list)
    for k in range(nm):
        i = mi[k]
        j = mj[k]
        fx, fy, mx, my = sparse_force(pax, pay, qax, qay, i, j, t + h, nx, ny, c, kb, K_s)
        sx = qax[i, j]
        sy = qay[i, j]
        kx[i, j], ky[i, j] = acceleration(
            fx,
            fy,
            mx,
            my,
            sx,
            sy,
            vx[i, j],
            vy[i, j],
            at(drag, i, j),
            at(inv_m, i, j),
            fric[i, j],
            moving[i, j],
        )


@nb.njit(**JIT)
def finish_list(
    mi,
    mj,
    nm,
    c,
    mat,
    ux,
    uy,
    vx,
    vy,
    slipping,
    draws,
    mu_s,
    mu_d,
    dux,
    duy,
    dvx,
    dvy,
    k4ux,
    k4uy,
    k4x,
    k4y,
    mask,
    fn,
    thr,
    fric,
):
    """``rk4.finish`` for the listed blocks only; returns the number still slipping."""
    h6 = c.h / 6.0
    nslip = 0
    for k in range(nm):
        i = mi[k]
        j = mj[k]
        ux[i, j], uy[i, j], vx[i, j], vy[i, j], what = rk_final(
            ux[i, j],
            uy[i, j],
            vx[i, j],
            vy[i, j],
            dux[i, j],
            duy[i, j],
            dvx[i, j],
            dvy[i, j],
            k4ux[i, j],
            k4uy[i, j],
            k4x[i, j],
            k4y[i, j],
            h6,
            mask[i, j],
        )
        if what == RESTUCK:
            restick(i, j, slipping, draws, mu_s, mu_d, c, mat, fn, thr, fric)
        nslip += what == SLIDING
    return nslip


@nb.njit(**JIT)
def sparse_after(mi, mj, nm, c, kb, ux, uy, vx, vy, pax, pay, qax, qay, pbx, pby, qbx, qby, fel_x, fel_y):
    """After the state update: restore the sparse-mode invariant for the blocks that moved and
    recompute the elastic force of each of them and of their neighbours (``kb`` the bond
    stiffnesses)."""
    nx, ny = ux.shape
    for k in range(nm):
        i = mi[k]
        j = mj[k]
        pax[i, j] = ux[i, j]
        pay[i, j] = uy[i, j]
        pbx[i, j] = ux[i, j]
        pby[i, j] = uy[i, j]
        qax[i, j] = vx[i, j]
        qay[i, j] = vy[i, j]
        qbx[i, j] = vx[i, j]
        qby[i, j] = vy[i, j]
    for k in range(nm):
        for di in range(-1, 2):
            i = mi[k] + di
            if i < 0 or i >= nx:
                continue
            for dj in range(-1, 2):
                j = mj[k] + dj
                if 0 <= j < ny:
                    fel_x[i, j], fel_y[i, j] = block_elastic(ux, uy, i, j, nx, ny, c.l, kb)
