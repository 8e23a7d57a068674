"""Write the frozen regression data: ``python -m tests.regression.freeze [CASE ...]``, or
``... freeze paper`` for the reduced-size figures of ``paper.py``.

Run it only for a deliberate change of results, and say so (with the size of the change) in the
commit that carries the new files. The platform is recorded beside the data.
"""

from __future__ import annotations

import platform
import sys
from pathlib import Path

import numba
import numpy as np

from .cases import CASES, MASKS, pattern_mask, run_case

DATA = Path(__file__).with_name("data")


def platform_tag() -> str:
    return f"{platform.machine()} {platform.system()} numpy {np.__version__} numba {numba.__version__}"


def main(argv: list[str]) -> None:
    DATA.mkdir(exist_ok=True)
    if argv == ["paper"]:  # the reduced-size figures (paper.py)
        import tempfile

        from .paper import freeze

        with tempfile.TemporaryDirectory() as tmp:
            freeze(Path(tmp))
        print("paper: figures 5a and 9 at size 'quick' frozen")
        return
    names = argv or list(CASES)
    for name in names:
        out = run_case(name)
        out["platform"] = np.array(platform_tag())
        np.savez_compressed(DATA / f"{name}.npz", **out)
        print(
            f"{name}: {len(out['series_mu'])} samples, mu_s = {float(out['mu_s']):.12g}, "
            f"mu_d = {float(out['mu_d']):.12g}"
        )
    if not argv:
        np.savez_compressed(DATA / "masks.npz", **{k: pattern_mask(k) for k in MASKS})
        print(f"masks: {len(MASKS)} patterns")


if __name__ == "__main__":
    main(sys.argv[1:])
