"""A run archive: the compact, committable form of a run cache, so that a long study stopped in
one place resumes in another.

The run cache (:class:`~springblock.studies.cache.RealisationCache`) keeps one NetCDF file per
finished run, with its series: about 150 kB at N = 40, too much to keep in a repository for a
study of hundreds of runs. An archive keeps one CSV row per run, everything a
:class:`~springblock.studies.realisation.Realisation` holds except the series (:data:`COLUMNS`),
about 300 bytes. A cache given an archive takes a run found there as done, so an ensemble grown
from R to R' reruns only the realisations the archive lacks.

A realisation read from an archive has empty series (``len(r.mu) == 0``); what needs them (the
mu(t) plots, the late kinetic average) says so through
:func:`~springblock.studies.realisation.require_series` instead of returning a wrong number. The
first prominent maximum of mu(t) (figure 5a's dip study) is archived as a number of its own
(``mu_s_first_peak``), so that study resumes from an archive too; an archive written before
that column existed lacks it, and asking for it says so.

Besides its own files, an archive reads the per-realisation CSVs that the figure recipes and
ensembles write (:func:`~springblock.studies.ensemble_io.write_csv`: ``run_key``, ``seed``,
``mu_s``, ``mu_d`` and their statuses), as committed in docs/data; the columns they lack are
None.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Iterable
from pathlib import Path

from springblock.errors import ConfigError
from springblock.io import write_text_atomic
from springblock.studies.realisation import Realisation

#: (column, Realisation attribute, unit) of an archive file, in order.
FIELDS = (
    ("run_key", "run_key", ""),
    ("seed", "seed", ""),
    ("mu_s", "mu_s", "1"),
    ("mu_d", "mu_d", "1"),
    ("status_mu_s", "status_s", ""),
    ("status_mu_d", "status_d", ""),
    ("t_peak_s", "t_peak", "s"),
    ("t_full_s", "t_full", "s"),
    ("kinetic_sd", "kinetic_sd", "1"),
    ("kinetic_slip_max", "kinetic_slip_max", "1"),
    ("kinetic_slip_mean", "kinetic_slip_mean", "1"),
    ("wall_time_s", "wall_time", "s"),
    ("time_step_s", "time_step", "s"),
    ("sample_interval_s", "sample_interval", "s"),
    ("mu_s_first_peak", "archived_first_peak", "1"),
)
COLUMNS = tuple(f[0] for f in FIELDS)
REQUIRED = ("run_key", "seed", "mu_s", "mu_d", "status_mu_s", "status_mu_d")
_TEXT = ("run_key", "status_s", "status_d")
_ZERO_DEFAULT = ("wall_time", "time_step", "sample_interval")  # Realisation's defaults are 0.0


def _cell(value) -> str:
    if value is None:
        return ""
    if isinstance(value, str):
        return value
    if isinstance(value, int | bool):
        return str(int(value))
    return repr(float(value))  # round-trips exactly


def _value(r: Realisation, attr: str):
    """The archived value of field ``attr`` of ``r``: the first prominent maximum is computed
    from the series where they are kept."""
    if attr == "archived_first_peak" and r.has_series:
        return r.first_peak()
    return getattr(r, attr)


def write_archive(realisations: Iterable[Realisation], path: str | Path) -> Path:
    """Write ``realisations`` (failed runs left out) as an archive file, one row per run key in
    key order (so that the same runs give the same file), atomically."""
    rows = {r.run_key: r for r in realisations if not r.is_failure}
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(COLUMNS)
    for key in sorted(rows):
        r = rows[key]
        w.writerow([_cell(_value(r, attr)) for _, attr, _ in FIELDS])
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    return write_text_atomic(path, buf.getvalue())


def read_archive(path: str | Path) -> dict[str, Realisation]:
    """The realisations of an archive file (or of a per-realisation CSV), by run key, without
    series; ConfigError naming the file if it is not one."""
    path = Path(path)
    out: dict[str, Realisation] = {}
    try:
        with open(path, newline="", encoding="utf-8") as fh:
            reader = csv.DictReader(fh)
            missing = [c for c in REQUIRED if c not in (reader.fieldnames or [])]
            if missing:
                raise ConfigError(
                    "resume_from", f"{path} is not a run archive (no column {', '.join(missing)})"
                )
            for n, row in enumerate(reader, start=2):
                r = _realisation(row, path, n)
                out[r.run_key] = r
    except OSError as exc:
        raise ConfigError("resume_from", f"cannot read {path}: {exc.strerror or exc}") from None
    except UnicodeDecodeError:
        raise ConfigError("resume_from", f"{path} is not a run archive (not UTF-8 text)") from None
    return out


def _realisation(row: dict[str, str], path: Path, line: int) -> Realisation:
    where = f"{path}, line {line}"
    values: dict = {}
    for col, attr, _ in FIELDS:
        text = (row.get(col) or "").strip()
        if attr in _TEXT:
            values[attr] = text
        elif attr == "seed":
            try:
                values[attr] = int(text)
            except ValueError:
                raise ConfigError("resume_from", f"{where}: seed {text!r} is not an integer") from None
        elif not text:
            values[attr] = 0.0 if attr in _ZERO_DEFAULT else None
        else:
            try:
                x = float(text)
            except ValueError:
                raise ConfigError("resume_from", f"{where}: {col} {text!r} is not a number") from None
            if not math.isfinite(x):
                raise ConfigError("resume_from", f"{where}: {col} is {text}, must be finite")
            values[attr] = x
    if not values["run_key"]:
        raise ConfigError("resume_from", f"{where}: empty run_key")
    if values["mu_s"] is None and values["status_s"] in ("", "ok"):
        raise ConfigError("resume_from", f"{where}: no mu_s and no reason for it")
    return Realisation(**values)


class RunArchive:
    """The runs of one or more archive files (a folder stands for every ``*.csv`` in it that is
    one), looked up by run key. A key found in two files with different coefficients is an
    error: the archive would not say which run is right."""

    def __init__(self, paths: Iterable[str | Path]):
        self.paths: list[Path] = []
        self._runs: dict[str, Realisation] = {}
        for p in paths:
            p = Path(p)
            if p.is_dir():
                files = sorted(f for f in p.glob("*.csv") if _is_archive(f))
                if not files:
                    raise ConfigError("resume_from", f"{p} holds no run archive (a *.csv with run_key)")
            elif p.is_file():
                files = [p]
            else:
                raise ConfigError("resume_from", f"{p} does not exist (a run archive file or folder)")
            for f in files:
                self._add(f)

    def _add(self, path: Path) -> None:
        for key, r in read_archive(path).items():
            old = self._runs.get(key)
            if old is not None and (old.mu_s, old.mu_d, old.seed) != (r.mu_s, r.mu_d, r.seed):
                raise ConfigError("resume_from", f"run {key} differs between {path} and an earlier file")
            if old is None or _richer(r, old):
                self._runs[key] = r
        self.paths.append(path)

    def __len__(self) -> int:
        return len(self._runs)

    def runs(self) -> dict[str, Realisation]:
        """Every archived run, by run key (a copy)."""
        return dict(self._runs)

    def get(self, key: str, seed: int) -> Realisation | None:
        """The archived run ``key`` (of ``seed``), or None."""
        r = self._runs.get(key)
        return r if r is not None and r.seed == seed else None


def _richer(a: Realisation, b: Realisation) -> bool:
    """Whether ``a`` keeps more of a run than ``b`` (an archive row beside a figure CSV row)."""

    def known(r: Realisation) -> int:
        return sum(getattr(r, attr) is not None for _, attr, _ in FIELDS)

    return known(a) > known(b)


def _is_archive(path: Path) -> bool:
    try:
        with open(path, newline="", encoding="utf-8") as fh:
            header = next(csv.reader(fh), [])
    except (OSError, UnicodeDecodeError):
        return False
    return all(c in header for c in REQUIRED)
