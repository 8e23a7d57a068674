"""The run archive (issue: the paper's open claims, "keep the run caches needed to resume a long
study in a compact, committed form"): it keeps every number of a run but its series, exactly; a
cache given one reruns nothing it holds; a study stopped in one folder resumes in another from
it, with the same numbers as without; the committed data of docs/reproduction.md are such an
archive; and what needs the series says so instead of giving a wrong number."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest

from springblock.cli import main
from springblock.errors import ConfigError
from springblock.model.params import Parameters
from springblock.paper import Context, load_all
from springblock.paper.variants import second_half
from springblock.studies.archive import COLUMNS, RunArchive, read_archive, write_archive
from springblock.studies.cache import RealisationCache
from springblock.studies.ensemble import EnsembleResult
from springblock.studies.ensemble_io import write_csv
from springblock.studies.realisation import Realisation, require_series
from springblock.studies.tasks import RunSpec

DATA = Path(__file__).resolve().parents[1] / "docs" / "data"


def _real(key: str, seed: int, **kw) -> Realisation:
    base = dict(
        mu_s=0.1 + 1e-17 * seed,
        mu_d=2.0 / 3.0,
        status_s="ok",
        status_d="ok",
        t_peak=1.2345678901234567e-4,
        t_full=3e-4,
        kinetic_sd=0.0123,
        kinetic_slip_max=0.5,
        kinetic_slip_mean=1 / 7,
        wall_time=12.5,
        time_step=1e-8,
        sample_interval=1e-7,
        mu=np.linspace(0, 1, 5),
        slip=np.zeros(5),
    )
    base.update(kw)
    return Realisation(seed, key, **base)


def test_archive_keeps_every_number_but_the_series_exactly(tmp_path):
    runs = [
        _real("b", 18446744073709551557),  # the largest 64-bit prime: seeds are unsigned 64-bit
        _real("a", 7, mu_d=None, status_d="no full detachment", t_full=None, kinetic_sd=None),
        Realisation.failed(3, "c", RuntimeError("lost")),  # failures are not kept
    ]
    path = write_archive(runs, tmp_path / "runs.csv")
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    assert tuple(rows[0]) == COLUMNS and [r[0] for r in rows[1:]] == ["a", "b"]  # key order
    back = read_archive(path)
    assert set(back) == {"a", "b"}
    for r in runs[:2]:
        got = back[r.run_key]
        for name in (
            "seed",
            "mu_s",
            "mu_d",
            "status_s",
            "status_d",
            "t_peak",
            "t_full",
            "kinetic_sd",
            "kinetic_slip_max",
            "kinetic_slip_mean",
            "wall_time",
            "time_step",
            "sample_interval",
        ):
            assert getattr(got, name) == getattr(r, name), name
        assert not got.has_series and r.has_series
        # the first prominent maximum of mu(t) is archived as a number, the series are not
        assert got.first_peak() == r.first_peak() and got.archived_first_peak == r.first_peak()
    assert back["b"].first_peak() == 1.0 and back["a"].first_peak() is None  # a: no full detachment
    # the same runs give the same file, whatever their order
    again = write_archive(runs[::-1], tmp_path / "again.csv")
    assert again.read_bytes() == path.read_bytes()


def test_a_figure_csv_is_an_archive_too(tmp_path):
    spec = RunSpec(Parameters(nx=8, ny=8), "smooth")
    r = _real(spec.with_seed(5).key(), 5)
    e = EnsembleResult(spec=spec, base_seed=5, seeds=[5], realisations=[r], case="smooth")
    back = read_archive(write_csv([e], tmp_path / "fig.csv"))[r.run_key]
    assert (back.seed, back.mu_s, back.mu_d, back.status_s) == (5, r.mu_s, r.mu_d, "ok")
    assert back.t_peak is None and back.kinetic_sd is None  # not in a figure CSV
    # a folder stands for its archives; a richer row wins over a figure row of the same run
    write_archive([r], tmp_path / "runs.csv")
    (tmp_path / "notes.csv").write_text("a,b\n1,2\n")  # not an archive: skipped in a folder
    both = RunArchive([tmp_path])
    assert len(both) == 1 and both.get(r.run_key, 5).t_peak == r.t_peak


def test_cache_takes_archived_runs_and_prefers_its_own_files(tmp_path):
    spec = RunSpec(Parameters(nx=8, ny=8), "smooth").with_seed(11)
    archived = _real(spec.key(), 11, mu_s=0.25)
    write_archive([archived], tmp_path / "runs.csv")
    cache = RealisationCache(tmp_path / "cache", RunArchive([tmp_path / "runs.csv"]))
    got = cache.get(spec)
    assert got is not None and got.mu_s == 0.25 and (cache.hits, cache.restored) == (1, 1)
    assert cache.get(spec.with_seed(12)) is None  # another seed: not archived
    own = _real(spec.key(), 11, mu_s=0.5)
    cache.put(spec, own)
    assert cache.get(spec).mu_s == 0.5 and cache.get(spec).has_series  # its own file first
    assert RealisationCache(tmp_path / "cache").get(spec.with_seed(12)) is None  # no archive


def test_bad_archives_are_refused_with_one_line(tmp_path):
    with pytest.raises(ConfigError, match="does not exist"):
        RunArchive([tmp_path / "nothing.csv"])
    (tmp_path / "x.csv").write_text("case,mu_s\nsmooth,0.5\n")
    with pytest.raises(ConfigError, match="not a run archive .no column run_key"):
        RunArchive([tmp_path / "x.csv"])
    with pytest.raises(ConfigError, match="holds no run archive"):
        RunArchive([tmp_path])
    good = write_archive([_real("k", 1)], tmp_path / "a.csv")
    text = good.read_text()
    (tmp_path / "nan.csv").write_text(text.replace("0.10000000000000002,", "nan,", 1))
    with pytest.raises(ConfigError, match="line 2: mu_s is nan, must be finite"):
        RunArchive([tmp_path / "nan.csv"])
    (tmp_path / "seed.csv").write_text(text.replace("k,1,", "k,one,", 1))
    with pytest.raises(ConfigError, match="seed 'one' is not an integer"):
        RunArchive([tmp_path / "seed.csv"])
    other = write_archive([_real("k", 1, mu_s=0.9)], tmp_path / "other" / "b.csv")
    with pytest.raises(ConfigError, match="run k differs between"):
        RunArchive([good, other])
    # the command line: exit status 2 and one line, no traceback
    assert (
        main(
            [
                "paper",
                "fig9",
                "--size",
                "tiny",
                "--out",
                str(tmp_path / "o"),
                "--resume-from",
                str(tmp_path / "none"),
            ]
        )
        == 2
    )


def test_what_needs_the_series_says_so():
    r = _real("k", 1, mu=np.zeros(0), slip=np.zeros(0))
    with pytest.raises(ConfigError, match="needs the mu.t. series of run k"):
        second_half(r)
    with pytest.raises(ConfigError, match="late kinetic"):
        e = EnsembleResult(RunSpec(Parameters(nx=8, ny=8), "smooth"), 1, [1], [r])
        e.late_kinetic()
    require_series(Realisation.failed(1, "k", RuntimeError("x")), "anything")  # a failure has none
    with pytest.raises(ConfigError, match="first prominent maximum"):  # an archive without it
        r.first_peak()
    assert _real("k", 1, mu=np.zeros(0), archived_first_peak=0.25).first_peak() == 0.25
    # as read from a figure's CSV: no series and no t_full either; it used to give None ("undefined"
    # in the dip study's table) without a word
    csv_row = _real("k", 1, mu=np.zeros(0), slip=np.zeros(0), t_full=None, t_peak=None)
    with pytest.raises(ConfigError, match="first prominent maximum"):
        csv_row.first_peak()
    with pytest.raises(ConfigError, match="needs the mu.t. series"):
        second_half(csv_row)
    with pytest.raises(ConfigError, match="late kinetic"):
        EnsembleResult(RunSpec(Parameters(nx=8, ny=8), "smooth"), 1, [1], [csv_row]).late_kinetic()
    # a run that never fully detached has no first peak, archived or not
    never = _real("k", 1, mu_s=None, mu_d=None, status_s="run too short", t_full=None, mu=np.zeros(0))
    assert never.first_peak() is None
    assert csv_row.fully_detached and not never.fully_detached


@pytest.mark.slow  # fig9 at size 'tiny' twice (about 20 s)
def test_a_study_resumes_elsewhere_from_its_archive_with_the_same_numbers(tmp_path, capsys):
    reg = load_all()
    first = Context(tmp_path / "a", size="tiny", realisations=2, workers=1, quiet=True)
    a = reg["fig9"].run(first)
    n_cases = len(list((tmp_path / "a" / "ensembles").glob("*-R2.nc")))
    assert main(["paper", "archive", "--out", str(tmp_path / "a"), "--quiet"]) == 0
    archive = tmp_path / "a" / "archive" / "runs.csv"
    assert len(read_archive(archive)) == 2 * n_cases
    # elsewhere, from the archive alone: R = 2 again runs nothing and decides the same
    again = Context(tmp_path / "b", size="tiny", realisations=2, workers=1, quiet=True, resume_from=[archive])
    b = reg["fig9"].run(again)
    assert again.restored == 2 * n_cases and not list((tmp_path / "b" / "ensembles" / "runs").glob("*.nc"))
    assert [c.verdict for c in b.checks] == [c.verdict for c in a.checks]
    assert [c.numbers for c in b.checks] == [c.numbers for c in a.checks]
    # growing to R = 3 runs only the third realisation of each case
    grow = Context(tmp_path / "b", size="tiny", realisations=3, workers=1, quiet=True, resume_from=[archive])
    reg["fig9"].run(grow)
    assert len(list((tmp_path / "b" / "ensembles" / "runs").glob("*.nc"))) == n_cases
    assert grow.restored == 2 * n_cases  # each archived run counted once, though looked up twice
    # and its archive holds all of them, the archived ones included
    argv = ["paper", "archive", "--out", str(tmp_path / "b"), "--resume-from", str(archive), "--quiet"]
    assert main(argv) == 0
    assert len(read_archive(tmp_path / "b" / "archive" / "runs.csv")) == 3 * n_cases
    assert f"{n_cases} from the run cache" in capsys.readouterr().out


@pytest.mark.slow  # fig5a-dip at size 'tiny' (about 15 s)
def test_the_dip_study_resumes_from_its_archive_first_peaks_included(tmp_path):
    # its second definition of (mu_s)_M needs the series, or the archived first peak of each run
    reg = load_all()
    a = reg["fig5a-dip"].run(Context(tmp_path / "a", size="tiny", workers=1, quiet=True))
    assert main(["paper", "archive", "--out", str(tmp_path / "a"), "--quiet"]) == 0
    archive = tmp_path / "a" / "archive" / "runs.csv"
    again = Context(tmp_path / "b", size="tiny", workers=1, quiet=True, resume_from=[archive])
    b = reg["fig5a-dip"].run(again)
    assert not list((tmp_path / "b" / "ensembles" / "runs").glob("*.nc"))  # nothing computed
    assert again.restored == len(read_archive(archive))  # the shifted masks' runs too (keyed by content)
    assert [c.format() for c in b.checks] == [c.format() for c in a.checks]
    peaks = "fig5a-dip/fig5a-dip_first_peak.csv"
    assert (tmp_path / "b" / peaks).read_bytes() == (tmp_path / "a" / peaks).read_bytes()
    # again in the same folder: now from the ensembles it saved, which keep the archived peaks
    (tmp_path / "b" / peaks).unlink()
    twice = Context(tmp_path / "b", size="tiny", workers=1, quiet=True)
    reg["fig5a-dip"].run(twice)
    assert twice.runs_done == 0 and twice.cached > 0
    assert (tmp_path / "b" / peaks).read_bytes() == (tmp_path / "a" / peaks).read_bytes()


@pytest.mark.slow  # figure 9 at the paper's size from the committed data, running nothing (about 10 s)
def test_the_committed_full_size_data_resume_figure_9_without_a_run(tmp_path):
    """docs/data/fig9_full.csv holds all ten realisations of every run figure 9 asks for at
    N = 120 (the run keys of today's code): the recipe remakes its verdicts from them alone."""
    ctx = Context(tmp_path, size="full", workers=1, quiet=True, resume_from=[DATA / "fig9_full.csv"])
    out = load_all()["fig9"].run(ctx)
    assert ctx.restored == 100 and ctx.runs_done == 0
    assert [c.verdict.split(" (")[0] for c in out.checks] == ["yes", "yes", "yes"]  # docs/reproduction.md
    with open(tmp_path / "fig9" / "fig9.csv", newline="") as fh:
        remade = {r["run_key"]: (r["mu_s"], r["mu_d"]) for r in csv.DictReader(fh)}
    with open(DATA / "fig9_full.csv", newline="") as fh:
        committed = {r["run_key"]: (r["mu_s"], r["mu_d"]) for r in csv.DictReader(fh)}
    assert remade == committed
