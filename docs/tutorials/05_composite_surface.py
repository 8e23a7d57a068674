# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # A composite surface in every direction
#
# Every block of a surface may have its own material: Young's modulus, density, share of the
# normal load and the distributions of its friction thresholds. This tutorial builds a
# composite surface, stiff pillars in a soft matrix with static thresholds graded along x,
# looks at its maps, runs it once, and scans both coefficients over the sliding angle with error
# bars, against the same pillars made of one material.
#
# The sizes are small so that the page builds in seconds: 16 x 16 blocks, 3 realisations per
# angle, five angles, a short kinetic phase. A real scan uses the paper's 120 x 120 blocks and
# 10 realisations.

# %% [markdown]
# ## The maps
#
# A [`Maps`][Maps] holds one map per parameter that varies, in any of the forms of the
# [how-to](../howto/maps.html): a constant, an array, a file, a gradient, regions of the
# contact mask, bands, patterns, composed. Here the contact blocks (the pillars) are of a
# 20 MPa material and the free blocks between them of a 5 MPa one; the mean static threshold
# rises linearly from 0.8 on the first column to 1.2 on the last (its mean stays at the
# paper's 1.0). [`Maps.resolve`][resolve] gives the values block by block, checked, as the run
# will use them.
#
# [Maps]: ../reference/model/maps.html#springblock.model.maps.Maps
# [resolve]: ../reference/model/maps.html#springblock.model.maps.Maps.resolve

# %%
import matplotlib.pyplot as plt
import numpy as np

import springblock as sb
from springblock import surface
from springblock.studies.executors import LocalExecutor
from springblock.studies.polar import polar_scan

N = 16
pillars = "square_pillars:n=4"
maps = sb.Maps(
    youngs_modulus={"regions": {"contact": "20 MPa", "free": "5 MPa"}},
    mu_s_mean={"gradient": "x", "range": [0.8, 1.2]},
)
print(maps.describe())

contact = surface.from_spec(pillars, N, N)
values = maps.resolve(N, N, contact)
fig, axes = plt.subplots(1, 3, figsize=(8, 2.8))
panels = [
    ("contact mask", contact, "Greys"),
    ("Young's modulus [MPa]", values["youngs_modulus"] / 1e6, "viridis"),
    ("mean static threshold", values["mu_s_mean"], "magma"),
]
for ax, (title, data, cmap) in zip(axes, panels):
    image = ax.imshow(np.asarray(data, float).T, origin="lower", cmap=cmap)
    ax.set_title(title, fontsize="small")
    ax.set_xlabel("i (x)")
    fig.colorbar(image, ax=ax, shrink=0.8)
axes[0].set_ylabel("j (y)")
fig.tight_layout()

# %% [markdown]
# ## One run
#
# [`simulate`][simulate] takes the maps beside the contact mask. The result keeps their values
# (`result.maps`, and the variables `map_<parameter>` of its `result.nc`) and their
# specification, so a run can always be traced back to the surface it was made on.
#
# [simulate]: ../reference/engine/run.html#springblock.engine.run.simulate

# %%
params = sb.Parameters(nx=N, ny=N, kinetic_duration=5e-5, seed=2018)
uniform = sb.simulate(params, contact)
composite = sb.simulate(params, contact, maps=maps)
for name, result in (("one material", uniform), ("composite", composite)):
    c = result.coefficients
    print(
        f"{name:13s} (mu_s)_M = {c.mu_s:.4f}, (mu_d)_M = {c.mu_d:.4f}, static peak at {c.t_peak * 1e3:.3f} ms"
    )
print("maps kept in the result:", sorted(composite.maps))

# %% [markdown]
# ## Friction against the sliding angle
#
# [`polar_scan`][polar_scan] takes the same maps; they are fixed to the mesh, as the pattern
# is, and the same at every angle. Every angle uses the same seeds, so the differences between
# angles are paired. The square pillars alone are symmetric under theta -> 90 - theta; the
# gradient along x is not, so any difference between 0 and 90 degrees on the composite surface
# comes from its material.
#
# [polar_scan]: ../reference/studies/polar.html#springblock.studies.polar.polar_scan

# %%
executor = LocalExecutor(workers=2)
try:
    scans = {
        name: polar_scan(pillars, "0:180:45", params=params, realisations=3, maps=m, executor=executor)
        for name, m in (("one material", None), ("composite", maps))
    }
finally:
    executor.close()

for scan in scans.values():
    print(scan.description)
    for angle, s, d in zip(scan.angles, scan.mu_s, scan.mu_d):
        print(
            f"  theta = {angle:4.0f} deg: (mu_s)_M = {s.mean:.4f} +- {s.sem:.4f}, "
            f"(mu_d)_M = {d.mean:.4f} +- {d.sem:.4f}"
        )
    print("  anisotropy of (mu_s)_M:", scan.anisotropy.format())

# %%
fig, (ax_s, ax_d) = plt.subplots(1, 2, figsize=(8, 3.2))
for name, scan in scans.items():
    for ax, stats in ((ax_s, scan.mu_s), (ax_d, scan.mu_d)):
        ax.errorbar(
            scan.angles,
            [s.mean for s in stats],
            yerr=[s.sem for s in stats],
            marker="o",
            capsize=3,
            label=name,
        )
ax_s.set_ylabel("(mu_s)_M")
ax_d.set_ylabel("(mu_d)_M")
for ax in (ax_s, ax_d):
    ax.set_xlabel("sliding angle theta [deg]")
ax_s.legend(fontsize="small")
fig.tight_layout()

# %% [markdown]
# With 3 realisations on 16 x 16 blocks the errors are large; whether a difference between the
# two surfaces, or between two angles, is real is read from the paired differences and their
# errors, not from the means alone (tutorial 2).
#
# On the command line the maps are the `[maps]` table of a configuration
# (`examples/composite-pillars.toml` holds this surface) or `--set maps.NAME=VALUE`:
#
# ```sh
# springblock surface show examples/composite-pillars.toml        # the mask and one panel per map
# springblock polar square_pillars:n=4 --config examples/composite-pillars.toml \
#     --n 16 --angles 0:180:45 --realisations 3 --out out/polar-composite
# ```
#
# `polar.nc` and `summary.txt` record the maps ([how-to](../howto/polar.html)).
