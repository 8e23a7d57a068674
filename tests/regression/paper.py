"""The reduced-size paper figures whose numbers and verdicts are frozen (``test_paper.py``).

Figures 5a and 9 at the size ``quick`` (24 x 24 blocks, 2 realisations: about a minute on 2
cores): every realisation's coefficients and every verdict. The sizes are far too small for the
paper's conclusions (docs/reproduction.md holds the full-size ones); what is frozen is that the
physics and the recipes give these numbers and these verdicts, so that a change which moves a
coefficient or flips a verdict fails a test and must be made on purpose (regenerate with
``python -m tests.regression.freeze paper``).
"""

from __future__ import annotations

import json
from pathlib import Path

from springblock.paper import Context, load_all
from springblock.studies.ensemble_io import read_csv

TARGETS = ("fig5a", "fig9")
DATA = Path(__file__).with_name("data") / "paper_quick.json"


def compute(out: Path) -> dict:
    """Run :data:`TARGETS` at size 'quick' into ``out``: per target, every run's coefficients by
    case and seed (as exact decimal strings) and every claim's verdict."""
    ctx = Context(out, size="quick", workers=2, quiet=True, command="tests.regression.paper")
    reg = load_all()
    frozen = {}
    try:
        for name in TARGETS:
            res = reg[name].run(ctx)
            runs = {
                f"{row['case']} | seed {row['seed']}": [repr(row["mu_s"]), repr(row["mu_d"])]
                for row in read_csv(out / name / f"{name}.csv")
            }
            frozen[name] = {"runs": runs, "verdicts": {c.claim: c.verdict for c in res.checks}}
    finally:
        ctx.close()
    return frozen


def load() -> dict:
    """The frozen numbers and verdicts."""
    return json.loads(DATA.read_text())


def freeze(out: Path) -> None:
    """Recompute and write :data:`DATA`."""
    DATA.write_text(json.dumps(compute(out), indent=1, sort_keys=True) + "\n")
