"""tools/recheck.py: committed runs recomputed bit for bit, and a changed value caught."""

from __future__ import annotations

import csv
import importlib.util
from pathlib import Path

import pytest

from springblock.paper.context import Context
from springblock.paper.targets import load_all

TOOL = Path(__file__).resolve().parents[1] / "tools" / "recheck.py"


def _tool():
    spec = importlib.util.spec_from_file_location("recheck", TOOL)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.slow  # fig9 at size 'tiny' (about 10 s), then two of its runs again
def test_recheck_agrees_with_a_study_and_catches_a_changed_value(tmp_path, capsys):
    load_all()["fig9"].run(Context(tmp_path / "a", size="tiny", realisations=2, workers=1, quiet=True))
    data = tmp_path / "a" / "fig9" / "fig9.csv"
    tool = _tool()
    assert tool.main(["fig9", str(data), "--size", "tiny", "--runs", "2"]) == 0
    assert capsys.readouterr().out.count("identical") == 2
    with open(data, newline="", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    for r in rows:  # the last bit of every committed (mu_s)_M changed
        r["mu_s"] = repr(float(r["mu_s"]) * (1 + 2**-52))
    bad = tmp_path / "bad.csv"
    with open(bad, "w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    assert tool.main(["fig9", str(bad), "--size", "tiny", "--runs", "1"]) == 1
    assert "DIFFERENT" in capsys.readouterr().out
    # the same cases at another size are other runs: refused by their keys, before any run
    assert tool.main(["fig9", str(data), "--size", "full", "--runs", "1"]) == 1
    assert "run key DIFFERS" in capsys.readouterr().out
    assert tool.main(["fig5a", str(data), "--size", "tiny"]) == 2  # no case of fig5a in fig9's file
