"""The time integrator (docs/model.md section 5.1): the step start (F_mot, detachment, friction
totals) and the stages of the fixed-step classical RK4 over the blocks that move, as whole-mesh
passes; ``advance.advance`` runs them in the order of a step.

Stuck blocks are frozen for the whole step: at every stage they have their step-start position
and zero velocity. The loops over a row have no branches (selects only), so that LLVM can
vectorise them; rows are shared among threads in the parallel variant, and every reduction over
blocks is made per row and then summed in row order, so that results do not depend on the number
of threads.
"""

from __future__ import annotations

import math

import numba as nb

from springblock.engine.kernels.damping import block_damping
from springblock.engine.kernels.friction import acceleration, detaches, restick, reverses
from springblock.engine.kernels.material import at
from springblock.engine.kernels.options import INLINE
from springblock.engine.kernels.springs import motor_force, pair_sum

# What the last stage of a step made of a moving block (rk_final).
FREE, SLIDING, RESTUCK = 0, 1, 2


def step_start(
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
    sparse,
    c,
    Ks,
    mask,
    thr,
    fric,
    fmx,
    fmy,
    moving,
    row_f,
    row_i,
):
    """Pass: F_mot at the step start into (fmx, fmy), the detachment of stuck blocks, which
    blocks move in this step (``moving``), and the per-row totals of F_fr and of the shear spring
    forces (``row_f``) and the per-row counts of slipping and ever-slipped blocks (``row_i``).

    The elastic forces come from the bond arrays ``B``, or in sparse mode from ``fel_x, fel_y``
    (kept up to date block by block, with the same bits). With ``c.damping_pull`` a stuck
    block also feels the bond damping of its moving neighbours, gamma m sum_j v_j (its own v is
    0), in its detachment test and in the static friction that holds it: from the damping bond
    arrays ``D`` of the step-start velocities, or block by block in sparse mode. Array names are those of the
    :class:`~.records.BlockState` and :class:`~.records.Work` records, ``c`` is the
    :class:`~.records.Constants` and ``Ks`` the shear springs' stiffness (``Material.K_s``)."""
    Vx, Vy = c.Vx, c.Vy
    nx, ny = ux.shape
    for i in nb.prange(nx):
        if sparse:
            for j in range(ny):
                fmx[i, j], fmy[i, j] = motor_force(
                    fel_x[i, j], fel_y[i, j], ux[i, j], uy[i, j], t, at(Ks, i, j), Vx, Vy
                )
        else:
            for j in range(ny):
                fmx[i, j], fmy[i, j] = motor_force(
                    pair_sum(B, i, j, 0), pair_sum(B, i, j, 1), ux[i, j], uy[i, j], t, at(Ks, i, j), Vx, Vy
                )
        sfx = 0.0
        sfy = 0.0
        ssx = 0.0
        ssy = 0.0
        nslip = 0
        never = 0
        # two copies of the row loop: the one without the pull is the loop as it was, so that a run
        # without it compiles to the same fast code (a branch inside the loop cost 8-28 %). Sharing
        # their body as one inlined helper was tried and measured 4x slower serial, 35x in sparse
        # mode (docs/performance.md, "The shared step-start helper, tried and reverted")
        if c.damping_pull:
            for j in range(ny):
                mx = fmx[i, j]
                my = fmy[i, j]
                if c.damping_pull and mask[i, j] and slipping[i, j] == 0:
                    if sparse:
                        px, py = block_damping(c.damping_law, vx, vy, i, j, nx, ny, c.gamma_m)
                    else:
                        px, py = pair_sum(D, i, j, 0), pair_sum(D, i, j, 1)
                    mx += px
                    my += py
                ks = at(Ks, i, j)
                ssx += ks * (Vx * t - ux[i, j])
                ssy += ks * (Vy * t - uy[i, j])
                if mask[i, j]:
                    if slipping[i, j] == 0 and detaches(mx, my, thr[i, j]):
                        slipping[i, j] = 1
                        ever[i, j] = 1
                    never += ever[i, j]
                    if slipping[i, j]:
                        nslip += 1
                        moving[i, j] = 1
                        # kinetic friction against the step-start velocity (against F_mot at rest)
                        sp = math.sqrt(vx[i, j] * vx[i, j] + vy[i, j] * vy[i, j])
                        if sp > 0.0:
                            sfx -= fric[i, j] * vx[i, j] / sp
                            sfy -= fric[i, j] * vy[i, j] / sp
                        else:
                            fm = math.sqrt(mx * mx + my * my)
                            if fm > 0.0:
                                sfx -= fric[i, j] * mx / fm
                                sfy -= fric[i, j] * my / fm
                    else:
                        moving[i, j] = 0
                        sfx -= mx
                        sfy -= my
                else:
                    moving[i, j] = 1
        else:
            for j in range(ny):
                mx = fmx[i, j]
                my = fmy[i, j]
                ks = at(Ks, i, j)
                ssx += ks * (Vx * t - ux[i, j])
                ssy += ks * (Vy * t - uy[i, j])
                if mask[i, j]:
                    if slipping[i, j] == 0 and detaches(mx, my, thr[i, j]):
                        slipping[i, j] = 1
                        ever[i, j] = 1
                    never += ever[i, j]
                    if slipping[i, j]:
                        nslip += 1
                        moving[i, j] = 1
                        # kinetic friction against the step-start velocity (against F_mot at rest)
                        sp = math.sqrt(vx[i, j] * vx[i, j] + vy[i, j] * vy[i, j])
                        if sp > 0.0:
                            sfx -= fric[i, j] * vx[i, j] / sp
                            sfy -= fric[i, j] * vy[i, j] / sp
                        else:
                            fm = math.sqrt(mx * mx + my * my)
                            if fm > 0.0:
                                sfx -= fric[i, j] * mx / fm
                                sfy -= fric[i, j] * my / fm
                    else:
                        moving[i, j] = 0
                        sfx -= mx
                        sfy -= my
                else:
                    moving[i, j] = 1
        row_f[i, 0] = sfx
        row_f[i, 1] = sfy
        row_f[i, 2] = ssx
        row_f[i, 3] = ssy
        row_i[i, 0] = nslip
        row_i[i, 1] = never


# The same pass, compiled serial in both sets of kernels (build.py): the step start of the sparse
# mode, a step of a few moving blocks, is too short to share among threads.
step_start_serial = step_start


def accelerations_from_motor(fmx, fmy, qx, qy, D, c, mat, fric, moving, ax, ay):
    """Pass: stage-1 accelerations (ax, ay) from the F_mot already computed at the step start,
    plus the damping bond forces in ``D`` when the damping law acts along the bonds; (qx, qy) is
    the step-start velocity, ``mat`` the :class:`~.records.Material` (drag and masses)."""
    drag, inv_m = mat.drag, mat.inv_m
    nx, ny = fmx.shape
    for i in nb.prange(nx):
        for j in range(ny):
            mx = fmx[i, j]
            my = fmy[i, j]
            fx = mx
            fy = my
            if c.bond_damped:
                fx += pair_sum(D, i, j, 0)
                fy += pair_sum(D, i, j, 1)
            # at rest, kinetic friction opposes the total force when the damping pull counts
            ax[i, j], ay[i, j] = acceleration(
                fx,
                fy,
                fx if c.damping_pull else mx,
                fy if c.damping_pull else my,
                qx[i, j],
                qy[i, j],
                qx[i, j],
                qy[i, j],
                at(drag, i, j),
                at(inv_m, i, j),
                fric[i, j],
                moving[i, j],
            )


def accelerations(px, py, qx, qy, vx, vy, t, B, D, c, mat, fric, moving, ax, ay):
    """Pass: the acceleration (ax, ay) of every moving block at a stage of positions (px, py) and
    velocities (qx, qy) at time ``t`` (zero for the others); (vx, vy) is the step-start velocity,
    ``B`` the spring bond arrays of the stage, ``D`` the damping ones (used when the damping law
    acts along the bonds), ``mat`` the :class:`~.records.Material`, ``fric`` = mu_d F_n."""
    Vx, Vy = c.Vx, c.Vy
    Ks, drag, inv_m = mat.K_s, mat.drag, mat.inv_m
    nx, ny = px.shape
    for i in nb.prange(nx):
        for j in range(ny):
            mx, my = motor_force(
                pair_sum(B, i, j, 0), pair_sum(B, i, j, 1), px[i, j], py[i, j], t, at(Ks, i, j), Vx, Vy
            )
            fx = mx
            fy = my
            if c.bond_damped:
                fx += pair_sum(D, i, j, 0)
                fy += pair_sum(D, i, j, 1)
            # at rest, kinetic friction opposes the total force when the damping pull counts
            ax[i, j], ay[i, j] = acceleration(
                fx,
                fy,
                fx if c.damping_pull else mx,
                fy if c.damping_pull else my,
                qx[i, j],
                qy[i, j],
                vx[i, j],
                vy[i, j],
                at(drag, i, j),
                at(inv_m, i, j),
                fric[i, j],
                moving[i, j],
            )


def rk_first(q, a, u, v, du, dv, dt, o, ov, moving):
    """Pass: stage 1 of the RK4 bookkeeping of one component: du = k1_u, dv = k1_v, next stage
    point o = u + dt k1_u, ov = v + dt k1_v, with k_u = q (the stage velocity) and k_v = a."""
    nx, ny = q.shape
    for i in nb.prange(nx):
        for j in range(ny):
            kv = q[i, j] if moving[i, j] != 0 else 0.0
            du[i, j] = kv
            dv[i, j] = a[i, j]
            o[i, j] = u[i, j] + dt * kv
            ov[i, j] = v[i, j] + dt * a[i, j]


def rk_stage(q, a, u, v, du, dv, w, dt, o, ov, moving):
    """Pass: RK4 bookkeeping of one component at stage 2 or 3: du += w k_u, dv += w k_v, next
    stage point o = u + dt k_u, ov = v + dt k_v, with k_u = q (the stage velocity) and k_v = a."""
    nx, ny = q.shape
    for i in nb.prange(nx):
        for j in range(ny):
            kv = q[i, j] if moving[i, j] != 0 else 0.0
            du[i, j] += w * kv
            dv[i, j] += w * a[i, j]
            o[i, j] = u[i, j] + dt * kv
            ov[i, j] = v[i, j] + dt * a[i, j]


@nb.njit(**INLINE)
def rk_final(ux, uy, vx, vy, dux, duy, dvx, dvy, k4ux, k4uy, k4x, k4y, h6, contact):
    """New (u, v) of a moving block from its RK4 sums, and what it is now: FREE (no contact),
    SLIDING (a contact block still slipping) or RESTUCK (its velocity turned by 90 degrees or
    more within the step: v = 0, the caller sticks it with ``friction.restick``). Scalars only,
    like ``friction.acceleration``."""
    nvx = vx + h6 * (dvx + k4x)
    nvy = vy + h6 * (dvy + k4y)
    what = FREE
    if contact:
        what = SLIDING
        if reverses(vx, vy, nvx, nvy):
            nvx = 0.0
            nvy = 0.0
            what = RESTUCK
    return ux + h6 * (dux + k4ux), uy + h6 * (duy + k4uy), nvx, nvy, what


def finish(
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
    h6,
    c,
    mat,
    mask,
    fn,
    thr,
    fric,
    moving,
    row_i,
):
    """Pass: the last RK4 stage, the new state, and the re-stick of blocks whose velocity turned
    back; the number of blocks still slipping per row into ``row_i[:, 0]``. (k4ux, k4uy) and
    (k4x, k4y) are the stage-4 velocity and acceleration, ``mat`` the :class:`~.records.Material`
    (the distributions of a redraw)."""
    nx, ny = ux.shape
    for i in nb.prange(nx):
        nslip = 0
        for j in range(ny):
            if moving[i, j] != 0:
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
        row_i[i, 0] = nslip
