"""Recompute committed runs with today's code and compare them bit for bit.

    .venv/bin/python tools/recheck.py fig9 docs/data/fig9_full.csv --runs 2 [--size full] [--seed 0]

Takes the recipe's cases as it would run them (its specs, adjusted as a Context adjusts them),
picks ``--runs`` rows of the committed per-realisation CSV at random (``--seed``), rebuilds each
run from its case and seed, checks that its run key is the committed one, runs it in this process
and compares (mu_s)_M and (mu_d)_M with the committed values by their ``repr`` (every bit).
Exit status 0 when every run agrees, 1 otherwise. A full-size patterned run takes about a minute
on one core.
"""

from __future__ import annotations

import argparse
import contextlib
import csv
import random
import sys
import tempfile
import time

from springblock.paper.context import Context
from springblock.paper.targets import load_all
from springblock.studies.realisation import realise
from springblock.studies.tasks import RunSpec


class _Recorded(Exception):
    """Stops a recipe once its first batch of cases is known."""


class _Recorder(Context):
    """A Context that records the cases a recipe asks for instead of running them."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.cases: dict[str, RunSpec] = {}

    def ensembles(self, cases, R, what="", partial=False):
        for case, spec in cases:
            spec = RunSpec(self.adjust(spec.params).replace(seed=self.base_seed), spec.surface, spec.label)
            if self.variant is not None:
                spec = self.variant.spec(spec, self.out_dir)
            self.cases[case] = spec
        raise _Recorded


def recorded_cases(figure: str, size: str, variant=None, folder=None) -> dict[str, RunSpec]:
    """The cases of ``figure``'s first batch, by name, as specs under the base seed (under the
    sensitivity study's ``variant``, a :class:`~springblock.paper.variants.Variant`, if given).
    A variant that writes mask files (``shifted``) writes them under ``folder``, which must then be
    given and kept while the specs are used (their run keys read the files)."""
    if folder is None:
        with tempfile.TemporaryDirectory() as tmp:
            return recorded_cases(figure, size, variant, tmp)
    ctx = _Recorder(folder, size=size, workers=1, quiet=True, variant=variant)
    with contextlib.suppress(_Recorded):
        load_all()[figure].run(ctx)
    return ctx.cases


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("figure", help="a target of `springblock paper` whose runs are in CSV")
    ap.add_argument("csv", help="its per-realisation CSV (docs/data/<figure>_full.csv)")
    ap.add_argument("--runs", type=int, default=2, help="how many committed runs to recompute")
    ap.add_argument("--size", default="full", help="the size the CSV was made at (default full)")
    ap.add_argument("--seed", type=int, default=0, help="seed of the random choice of rows")
    args = ap.parse_args(argv)
    cases = recorded_cases(args.figure, args.size)
    with open(args.csv, newline="", encoding="utf-8") as fh:
        rows = [r for r in csv.DictReader(fh) if r["case"] in cases]
    if not rows:
        print(
            f"recheck: no row of {args.csv} is a case of {args.figure} at size {args.size}", file=sys.stderr
        )
        return 2
    ok = True
    for row in random.Random(args.seed).sample(rows, min(args.runs, len(rows))):
        spec = cases[row["case"]].with_seed(int(row["seed"]))
        same_key = spec.key() == row["run_key"]
        t0 = time.perf_counter()
        r = realise(spec) if same_key else None
        got = (repr(r.mu_s), repr(r.mu_d)) if r is not None else ("-", "-")
        agree = same_key and got == (row["mu_s"], row["mu_d"])
        ok &= agree
        print(
            f"{row['case']}, seed {row['seed']}: run key {'same' if same_key else 'DIFFERS'}; "
            f"mu_s {got[0]} (committed {row['mu_s']}), mu_d {got[1]} (committed {row['mu_d']}): "
            f"{'identical' if agree else 'DIFFERENT'} ({time.perf_counter() - t0:.0f} s)",
            flush=True,
        )
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
