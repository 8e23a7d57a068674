"""Give committed runs the run keys that today's code gives them, so that ``--resume-from`` finds
them again.

    .venv/bin/python tools/rekey.py FIGURE CSV... --size report [--variant shifted]
        [--archive docs/data/sensitivity_report/runs.csv]

Run keys of mask-file surfaces used to include the file's path; they now depend on its content
only (CHANGELOG). Rows committed before carry the old keys, so a study resumed from them reruns
those runs. This takes the recipe's cases as it would run them (``tools/recheck.py``, under the
sensitivity study's ``--variant`` if given), rebuilds each row's run from its case and seed, and
writes its key into the ``run_key`` column of every CSV given (per-realisation CSVs with a
``case`` column). Rows of an ``--archive`` (no ``case`` column) take the new key of the row that
had the same old key. Nothing else in the files changes, and a file is rewritten atomically only
where a key changed. Prints how many keys changed per file; exit status 1 if a row's case is not
one of the recipe's (nothing is written then).
"""

from __future__ import annotations

import argparse
import csv
import io
import sys
import tempfile
from pathlib import Path

from recheck import recorded_cases

from springblock.io import write_text_atomic
from springblock.paper.variants import VARIANTS


def _read(path: Path) -> tuple[list[str], list[dict[str, str]]]:
    with open(path, newline="", encoding="utf-8") as fh:
        reader = csv.DictReader(fh)
        return list(reader.fieldnames or []), list(reader)


def _write(path: Path, fields: list[str], rows: list[dict[str, str]]) -> None:
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=fields, lineterminator="\n")
    w.writeheader()
    w.writerows(rows)
    write_text_atomic(path, buf.getvalue())


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("figure", help="the target of `springblock paper` whose runs the CSVs hold")
    ap.add_argument("csv", nargs="+", type=Path, help="its per-realisation CSVs (with a case column)")
    ap.add_argument("--size", default="full", help="the size the CSVs were made at (default full)")
    ap.add_argument("--variant", choices=sorted(VARIANTS), help="the sensitivity study's variant")
    ap.add_argument("--archive", type=Path, action="append", default=[], help="a run archive to rekey too")
    args = ap.parse_args(argv)
    variant = VARIANTS[args.variant] if args.variant else None
    new_of: dict[str, str] = {}
    tables = {}
    with tempfile.TemporaryDirectory() as tmp:
        cases = recorded_cases(args.figure, args.size, variant, tmp)
        for path in args.csv:
            fields, rows = _read(path)
            unknown = sorted({r["case"] for r in rows} - set(cases))
            if unknown:
                msg = f"rekey: {path}: cases not in {args.figure} at size {args.size}: {unknown}"
                print(msg, file=sys.stderr)
                return 1
            for r in rows:
                key = cases[r["case"]].with_seed(int(r["seed"])).key()
                new_of[r["run_key"]] = key
            tables[path] = (fields, rows)
    for path in args.archive:
        tables[path] = _read(path)
    for path, (fields, rows) in tables.items():
        changed = 0
        for r in rows:
            key = new_of.get(r["run_key"], r["run_key"])
            changed += key != r["run_key"]
            r["run_key"] = key
        if changed:
            _write(path, fields, rows)
        print(f"{path}: {changed} of {len(rows)} run keys changed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
