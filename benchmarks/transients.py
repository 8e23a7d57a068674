"""Where a patterned run's steps go: how much of the mesh carries a transient, step by step.

A time-step or multirate scheme may coarsen only where nothing needs the fine step: no contact
block slipping or about to, and the free blocks' transient (their unbalanced force
|F_mot - gamma m v|, zero in quasi-static motion under absolute damping) below a tolerance.
Quiet stepping (docs/model.md section 5.5) needs the tolerance near 1e-3 of the mean static
threshold to stay within the accuracy contract (docs/performance.md). This script measures, on
one fine run (paper defaults, seed 0), every ``--every`` steps:

- whether a contact block slips;
- for each tolerance (in units of the mean static threshold (mu_s)_m F_n), the share of the free
  blocks whose unbalanced force is above it, and whether any is;

separately for the static phase (before full detachment) and the kinetic phase. From the shares
it prints the bound on the cost of an ideal local scheme (fine steps for exactly the unsettled
free blocks and nothing else, coarse steps of q h for the rest at no other cost) relative to the
fine dense stepping: 1/q + share. Forces are computed here with NumPy from the state (independent
of the kernel's bond arrays).

    .venv/bin/python benchmarks/transients.py [--n 120] [--surface square_pillars:n=10]
        [--every 50] [--tols 1e-1,1e-2,1e-3,1e-4] [--q 8] [--kinetic 1e-4]
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

# the 4 bond directions of each block to a neighbour with a larger index: (di, dj, relative k)
BONDS = ((1, 0, 1.0), (0, 1, 1.0), (1, 1, 0.5), (1, -1, 0.5))


def elastic_force(ux, uy, l, k_int):
    """F_el [N] on every block: each spring once, its force added to one end and taken from the
    other (exact geometry, free boundaries)."""
    nx, ny = ux.shape
    fx = np.zeros_like(ux)
    fy = np.zeros_like(uy)
    for di, dj, rel in BONDS:
        a = (slice(0, nx - di), slice(max(0, -dj), ny - max(0, dj)))
        b = (slice(di, nx), slice(max(0, dj), ny - max(0, -dj)))
        dx = di * l + ux[b] - ux[a]
        dy = dj * l + uy[b] - uy[a]
        r = np.hypot(dx, dy)
        m = rel * k_int * (r - l * math.hypot(di, dj)) / r
        fx[a] += m * dx
        fy[a] += m * dy
        fx[b] -= m * dx
        fy[b] -= m * dy
    return fx, fy


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=120)
    ap.add_argument("--surface", default="square_pillars:n=10")
    ap.add_argument("--every", type=int, default=50, help="steps between samples")
    ap.add_argument("--tols", default="1e-1,1e-2,1e-3,1e-4")
    ap.add_argument("--q", type=int, default=8, help="coarse step of the ideal local scheme, in steps")
    ap.add_argument("--kinetic", type=float, default=1e-4, help="kinetic phase after full detachment [s]")
    a = ap.parse_args(argv)
    tols = [float(x) for x in a.tols.split(",")]

    import springblock as sb
    from springblock import surface

    p = sb.Parameters(nx=a.n, ny=a.n).replace(kinetic_duration=a.kinetic)
    mask = surface.from_spec(a.surface, a.n, a.n)
    run = sb.Run(p, mask, parallel=False)
    threshold = p.mu_s_mean * p.F_N / np.count_nonzero(mask)
    drag = p.damping * p.mass
    if p.damping_mode != "absolute":
        raise SystemExit("transients.py: absolute damping only (the unbalanced force is then local)")
    ux_, uy_ = p.slider_direction
    vx, vy = p.slider_velocity * ux_, p.slider_velocity * uy_
    free = ~mask
    rows = []
    t0 = time.perf_counter()
    while not run.done:
        n = run.advance(run.step + a.every)
        s = run.state
        t = n * p.time_step
        ex, ey = elastic_force(s.ux, s.uy, p.spacing, p.K_int)
        fx = ex + p.K_s * (vx * t - s.ux) - drag * s.vx
        fy = ey + p.K_s * (vy * t - s.uy) - drag * s.vy
        f = np.hypot(fx, fy)[free] / threshold
        rows.append([n, np.count_nonzero(s.slipping)] + [np.mean(f > tol) for tol in tols])
    wall = time.perf_counter() - t0
    r = np.array(rows)
    full = run.full_detachment_step
    print(
        f"{a.surface}, N = {a.n}, seed {p.seed}: {int(r[-1, 0])} steps, full detachment at step {full}; "
        f"sampled every {a.every} steps; {wall:.0f} s"
    )
    print(
        f"{'phase':8s} {'samples':>7s} {'slip':>6s} {'tol':>7s} {'any above':>9s} {'mean share':>10s} "
        f"{'median':>7s} {'ideal local cost (q=' + str(a.q) + ')':>22s}"
    )
    for phase, sel in (("static", r[:, 0] < full), ("kinetic", r[:, 0] >= full)):
        rr = r[sel]
        if not len(rr):
            continue
        slip = np.mean(rr[:, 1] > 0)
        for k, tol in enumerate(tols):
            share = rr[:, 2 + k]
            cost = 1.0 / a.q + share.mean()
            print(
                f"{phase:8s} {len(rr):7d} {slip:6.2f} {tol:7.0e} {np.mean(share > 0):9.2f} "
                f"{share.mean():10.3f} {np.median(share):7.3f} {cost:14.2f} ({1 / cost:.1f}x)"
            )


if __name__ == "__main__":
    main()
