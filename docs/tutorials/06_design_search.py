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
# # A design search
#
# A sweep runs every point of a grid; a design search *looks* for the best point of a space,
# proposing each new design from the ones already run (Optuna's samplers). This tutorial searches
# square pillars of a material of their own on a base of 10 MPa: the pillars' size and their
# Young's modulus, for the highest static friction (mu_s)_M. It declares the space and the
# objective, runs the search into a folder, reads the table of trials, the best design and its
# confirmed coefficients with their errors, draws the history of the search, and runs the best
# design again from the configuration file the search wrote.
#
# The sizes are small so that the page builds in seconds: 12 x 12 blocks, a slider ten times the
# paper's (a short static phase), 10 designs of 2 realisations each. A real search uses a larger
# mesh, 3 to 10 realisations and tens of designs ([how-to](../howto/design.html)); its cost is
# designs x realisations runs.

# %% [markdown]
# ## The space and the objective
#
# A design is declared as `springblock design` reads it: a `[design]` table with the budget, the
# base configuration, the objectives and the space. Each key of `[design.space]` is a dimension:
# `surface.n` takes the integers 1 ... 3, and `maps.youngs_modulus` is a *family* of
# [maps](../howto/maps.html): the modulus is a region map (one value on the contact blocks, the
# pillars, one on the free blocks), and its value on the pillars is a range, log-uniform in
# 5 ... 40 MPa. That range is a dimension of its own, `maps.youngs_modulus.regions.contact`.
#
# [`parse_design`][parse_design] reads the table (here from TOML text; [`load_design`][load_design]
# reads a file) and checks every key before anything runs.
#
# [parse_design]: ../reference/studies/design_spec.html#springblock.studies.design_spec.parse_design
# [load_design]: ../reference/studies/design_spec.html#springblock.studies.design_spec.load_design

# %%
import tempfile
import tomllib
from pathlib import Path

from springblock.studies.design_spec import parse_design

DESIGN = """
[design]
trials = 10                 # designs evaluated
realisations = 2            # per design: the same two seeds for every design
confirm_realisations = 4    # the best designs are run again with four
confirm_best = 2
sampler = "tpe"
seed = 1

[design.base.mesh]
n = 12
[design.base.load]
slider_velocity = "5 mm/s"
[design.base.run]
kinetic_duration = "0.03 ms"
[design.base.surface]
pattern = "square_pillars"
n = 2

[[design.objective]]
measure = "mu_s"
direction = "maximize"

[design.space]
"surface.n" = {int = [1, 3]}
"maps.youngs_modulus" = {regions = {contact = {float = [5, 40], unit = "MPa", log = true}, free = "10 MPa"}}
"""
spec = parse_design(tomllib.loads(DESIGN), source="tutorial")
for line in spec.space.describe():
    print(line)
print(spec.objectives[0].describe(), "- runs per design:", spec.realisations)

# %% [markdown]
# ## Running the search
#
# [`run_design`][run_design] searches into a folder: the Optuna study is `study.db` there, each
# finished run is kept in `runs/`, so the same call again resumes (or extends, with a larger
# `trials`) without running anything twice. The runs of a batch of trials go to an executor, here
# two local processes. [`write_design`][write_design] writes the files: `trials.csv`,
# `confirmed.csv`, `best.toml`, `history.png`, `summary.txt`.
#
# [run_design]: ../reference/studies/design.html#springblock.studies.design.run_design
# [write_design]: ../reference/studies/design_io.html#springblock.studies.design_io.write_design

# %%
from springblock.studies.design import run_design
from springblock.studies.design_io import write_design
from springblock.studies.executors import LocalExecutor

out = Path(tempfile.mkdtemp()) / "design"
executor = LocalExecutor(workers=2)
try:
    result = run_design(spec, out, executor=executor, batch=2)
finally:
    executor.close()
write_design(result, out)
print(f"{len(result.trials)} trials, {len(result.evaluated)} designs evaluated; stopped: {result.stopped}")
print(sorted(p.name for p in out.iterdir()))

# %% [markdown]
# ## The trials
#
# `trials.csv` has one row per trial: its state, the value of every dimension (the modulus of the
# pillars in MPa, the unit of its range), the measure with its standard error over the
# realisations, and the run key of the design. A trial that proposed a design already run is a
# `duplicate` and costs nothing; one that cannot run (a map out of range, a size that does not fit
# the mesh) is `invalid`, with its reason.

# %%
import pandas as pd

trials = pd.read_csv(out / "trials.csv")
columns = ["trial", "state", "surface.n", "maps.youngs_modulus.regions.contact [MPa]", "mu_s", "mu_s_sem"]
print(trials[columns].to_string(index=False, float_format=lambda v: f"{v:.4f}"))

# %% [markdown]
# ## The best design
#
# The best of many noisy means is biased upwards, so the best designs are run again with
# `confirm_realisations` (their first runs come from the cache) and the best is chosen on those
# values: `result.best`, with its point, its run (surface and maps) and its measures with their
# standard errors.

# %%
for d in result.confirmed:
    mark = "  <- best" if d.trial == result.best.trial else ""
    mean, sem = d.measures["mu_s"]
    print(f"trial {d.trial}: {d.point} -> (mu_s)_M = {mean:.4f} +- {sem:.4f} ({d.realisations} runs){mark}")
best = result.best
print("surface:", best.spec.surface)
print("maps:", best.spec.maps.describe())

# %% [markdown]
# ## The history of the search
#
# `history.png` draws the objective of every design against the trial, with its error bar, the
# best so far and the confirmed designs (a search of several objectives also draws `pareto.png`,
# its Pareto front). Ten trials are TPE's random start (it models the space from the eleventh
# trial on), so this history is a random search; a real one gives tens of trials. Here the
# measures against the two dimensions say more: the modulus of the pillars on the horizontal
# axis, one colour per pillar size.

# %%
from IPython.display import Image, display

display(Image(filename=str(out / "history.png"), width=520))

# %%
import matplotlib.pyplot as plt

done = trials[trials["state"] == "complete"]
fig, ax = plt.subplots(figsize=(5, 3.2))
for n, group in done.groupby("surface.n"):
    E = group["maps.youngs_modulus.regions.contact [MPa]"]
    ax.errorbar(E, group["mu_s"], yerr=group["mu_s_sem"], fmt="o", capsize=3, label=f"pillars n = {n}")
ax.set_xscale("log")
ax.set_xlabel("Young's modulus of the pillars [MPa] (base: 10 MPa)")
ax.set_ylabel("(mu_s)_M")
ax.legend(fontsize="small")
fig.tight_layout()

# %% [markdown]
# ## The best design as a run
#
# `best.toml` is a complete configuration, its maps in a `[maps]` table (SI units), that
# `springblock run best.toml` takes as it is. Read back, it is the same run as the search's (the
# same run key), at the base seed.

# %%
from springblock.model import config
from springblock.studies.tasks import RunSpec, execute

text = (out / "best.toml").read_text()
print(text[text.index("[surface]") :])
rc = config.load(out / "best.toml")
run = RunSpec(rc.params, rc.surface, maps=rc.maps)
print("same run as the search's best design:", run.key() == best.spec.key())
print(execute(run).coefficients)

# %% [markdown]
# On the command line the same search is `springblock design design.toml --out out/design`, with
# the `[design]` table above in `design.toml`; `--dry-run` checks it and prints the space and the
# cost, and the same command again resumes a search that was stopped. The how-to on
# [inverse design](../howto/design.html) describes every key, the samplers, and the lists and
# families of maps.
