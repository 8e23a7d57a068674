"""Every paper recipe runs at size 'tiny' and its files open; the command line; caching; videos."""

from __future__ import annotations

import csv
import sys
import types

import numpy as np
import pytest
import xarray as xr

from springblock import cli
from springblock.observe.fields import edge_masks
from springblock.observe.fronts import clusters, front_shape
from springblock.paper import Context, figure_targets, load_all, video_targets
from springblock.paper.fig7 import scaled
from springblock.paper.verdicts import OUTCOMES, Check

PNG = b"\x89PNG\r\n\x1a\n"
FIGURES = ["fig1a", "fig1aa", "fig1b", "fig2", "fig4", "fig5a", "fig5b", "fig7a", "fig7b", "fig9"]
# Studies that decide the text's claims beside the figures (docs/reproduction.md): a summary and a
# CSV each, no figure of the paper's.
STUDIES = ["fig1b-scan", "fig2-relax", "fig4-shapes", "fig5a-dip", "fig7a-ratchet", "fig7a-meander"]
STUDIES += ["fig7b-ratchet", "fig7b-meander"]
# Variables every figure's data file must hold.
ENSEMBLE_DATA = {"seed", "mu_s", "mu_d", "mu_s_mean", "mu_s_sem", "mu_d_mean", "mu_d_sem", "kinetic_sd_mean"}
DATA = dict.fromkeys(FIGURES, ENSEMBLE_DATA) | {
    "fig2": {"mu", "deformation", "displacement", "stress", "contact"},
    "fig4": {"sigma_x_normalised", "sigma_y_normalised", "contact", "edge"},
}


def test_registry_has_every_target():
    reg = load_all()
    assert figure_targets() == [  # the paper's order, each study after its figure
        *["fig1a", "fig1aa", "fig1b", "fig1b-scan", "fig2", "fig2-relax", "fig4", "fig4-shapes"],
        *["fig5a", "fig5a-dip", "fig5b", "fig7a", "fig7a-meander", "fig7a-ratchet"],
        *["fig7b", "fig7b-meander", "fig7b-ratchet", "fig9"],
    ]
    assert video_targets() == ["video1", "video2", "video3", "video4"]
    studies = [n for n, e in reg.items() if e.kind == "study"]  # sensitivity-*: not among 'all'
    assert studies and all(n.startswith("sensitivity-") for n in studies)
    videos = ["video1", "video2", "video3", "video4"]
    assert list(reg) == figure_targets() + videos + studies + ["archive", "reanalysis", "sensitivity"]
    assert reg["reanalysis"].kind == "analysis"  # of committed data: not among 'all' or 'videos'
    assert reg["fig5b"].name == "fig5b" and reg["fig5b"].kind == "figure" and "dynamic" in reg["fig5b"].title
    assert reg["video2"].kind == "video" and reg["video2"].run.__name__ == "video2"


def test_a_verdict_starts_with_an_outcome():
    assert Check("c", "n", "not resolved (within the error bars)").outcome == "not resolved"
    assert Check("c", "n", "no (see numbers)").outcome == "no"
    assert Check("c", "n", "not tested at this size").outcome == "not tested"
    with pytest.raises(ValueError, match="does not start with"):
        Check("c", "n", "maybe")
    with pytest.raises(ValueError):
        Check("c", "n", "nothing")  # "no" is a word, not a prefix


@pytest.fixture(scope="module")
def made(tmp_path_factory):
    out = tmp_path_factory.mktemp("paper")
    ctx = Context(out, size="tiny", workers=2, quiet=True, command="test")
    reg = load_all()
    results = {}
    runs = {}
    try:
        for name in FIGURES + STUDIES:
            before = ctx.runs_done
            results[name] = reg[name].run(ctx)
            runs[name] = ctx.runs_done - before
    finally:
        ctx.close()
    return out, results, runs


@pytest.mark.slow  # uses made: every recipe run at size 'tiny' (20-50 s)
@pytest.mark.parametrize("name", FIGURES)
def test_recipe_files_open(made, name):
    out, results, _ = made
    res = results[name]
    d = out / name
    png = d / f"{name}.png"
    assert png.read_bytes()[:8] == PNG
    from PIL import Image

    with Image.open(png) as im:
        assert im.size[0] > 400 and im.size[1] > 300
    with xr.open_dataset(d / f"{name}.nc", engine="h5netcdf") as ds:
        assert DATA[name] <= set(ds.variables)
    assert (d / f"{name}.csv").read_text().count("\n") >= 2
    summary = (d / "summary.txt").read_text()
    assert summary.startswith(f"{name}:")
    assert "size 'tiny'" in summary and "claims of the paper (docs/reproduction.md" in summary
    assert res.checks and all(c.outcome in OUTCOMES for c in res.checks)
    assert all(c.format() in summary for c in res.checks)  # every claim, its numbers and verdict
    assert d / "summary.txt" in res.files and all(p.exists() for p in res.files)


@pytest.mark.slow  # uses made: every recipe run at size 'tiny' (20-50 s)
@pytest.mark.parametrize("name", STUDIES)
def test_study_files_hold_their_verdicts(made, name):
    out, results, _ = made
    res = results[name]
    d = out / name
    assert (d / f"{name}.csv").read_text().count("\n") >= 2
    summary = (d / "summary.txt").read_text()
    assert summary.startswith(f"{name}:") and "size 'tiny'" in summary
    assert res.checks and all(c.format() in summary for c in res.checks)
    assert all(p.exists() for p in res.files)


@pytest.mark.slow  # uses made: every recipe run at size 'tiny' (20-50 s)
@pytest.mark.parametrize("name", ["fig1a", "fig1aa", "fig1b", "fig5a", "fig5b", "fig7a", "fig7b", "fig9"])
def test_ensemble_figures_have_mean_and_error(made, name):
    out, _, _ = made
    summary = (out / name / "summary.txt").read_text()
    assert "±" in summary
    with xr.open_dataset(out / name / f"{name}.nc", engine="h5netcdf") as ds:
        assert ds["mu_s"].dims == ("case", "realisation")
        assert np.isfinite(ds["mu_s_mean"].values).all()
        assert (ds["mu_s_sem"].values > 0).all()


@pytest.mark.slow  # uses made: every recipe run at size 'tiny' (20-50 s)
def test_normalised_values_in_data(made):
    out, _, _ = made
    with xr.open_dataset(out / "fig5a" / "fig5a.nc", engine="h5netcdf") as ds:
        cases = list(ds["case"].values)
        assert "smooth" in cases
        k = cases.index("transversal_grooves n_g=1")
        m = ds["mu_s_mean"].values
        assert ds["mu_s_normalised"].values[k] == pytest.approx(m[k] / m[cases.index("smooth")])
        assert np.isnan(ds["mu_s_normalised"].values[cases.index("smooth")])


@pytest.mark.slow  # uses made: every recipe run at size 'tiny' (20-50 s)
def test_fig5b_reuses_fig5a_runs(made):
    _, _, runs = made
    assert runs["fig5a"] > 0 and runs["fig5b"] == 0


@pytest.mark.slow  # uses made: every recipe run at size 'tiny' (20-50 s)
def test_fig2_second_run_identical(made):
    out, _, _ = made
    text = (out / "fig2" / "summary.txt").read_text()
    assert "second run identical to the first" in text and ": yes;" in text
    with xr.open_dataset(out / "fig2" / "fig2.nc", engine="h5netcdf") as ds:
        assert "deformation" in ds and ds.sizes["snapshot"] >= 5


@pytest.mark.slow  # uses made: every recipe run at size 'tiny' (20-50 s)
def test_fig4_before_motion(made):
    out, _, _ = made
    with xr.open_dataset(out / "fig4" / "fig4.nc", engine="h5netcdf") as ds:
        assert ds.attrs["before_motion"] == 1
        sx = ds["sigma_x_normalised"].values
        c = ds["contact"].values.astype(bool)
        _, interior = edge_masks(c)
        if interior.any():
            assert np.allclose(sx[interior], 1.0, atol=1e-9)  # blocks far from the cavities read 1


@pytest.mark.slow  # uses made: every recipe run at size 'tiny' (20-50 s)
def test_command_line(made, capsys):
    out, _, _ = made
    # every ensemble of fig9 is in the cache: the command only reads and redraws
    assert cli.main(["paper", "fig9", "--size", "tiny", "--out", str(out), "--workers", "1", "--quiet"]) == 0
    text = capsys.readouterr().out
    assert "fig9: rectangular pillars" in text and "0 runs" in text
    assert cli.main(["paper", "--list"]) == 0
    assert "fig7b" in capsys.readouterr().out


def test_command_line_errors(capsys, tmp_path):
    assert cli.main(["paper", "fig6", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "unknown target 'fig6'" in err
    assert cli.main(["paper", "--out", str(tmp_path)]) == 2
    assert cli.main(["paper", "fig1a", "--quick", "--size", "full", "--out", str(tmp_path)]) == 2
    assert cli.main(["paper", "fig1a", "--realisations", "0"]) == 2


def test_video_target_calls_movie_lazily(monkeypatch, tmp_path):
    calls = []

    def paper_video(name, out_dir, quick):
        calls.append((name, str(out_dir), quick))
        p = tmp_path / f"{name}.mp4"
        p.write_bytes(b"")
        return [p]

    monkeypatch.setitem(sys.modules, "springblock.viz.movie", types.SimpleNamespace(paper_video=paper_video))
    ctx = Context(tmp_path, size="quick", workers=1, quiet=True)
    res = load_all()["video3"].run(ctx)
    assert calls == [("video3", str(tmp_path / "video3"), True)]
    assert res.files == [tmp_path / "video3.mp4"]


def test_videos_target_on_the_command_line(monkeypatch, tmp_path):
    """``springblock paper videos`` makes the four videos (the recipe modules are imported first,
    as the command line does, so a name clash with the ``videos`` module would show here)."""
    calls = []

    def paper_video(name, out_dir, quick):
        calls.append(name)
        return []

    monkeypatch.setattr("springblock.viz.movie.paper_video", paper_video)
    load_all()
    assert cli.main(["paper", "videos", "--quick", "--out", str(tmp_path), "--quiet"]) == 0
    assert calls == ["video1", "video2", "video3", "video4"]


def test_helpers():
    assert scaled("s6_10_4", 2) == "s3_5_2" and scaled("s20_4_16", 2) == "s10_2_8"
    with pytest.raises(ValueError):
        scaled("s6_5_4", 2)
    m = np.zeros((9, 7), bool)
    m[1:4, 2:4] = True
    m[6, 6] = True
    lab = clusters(m)
    assert lab.max() == 2 and (lab == lab[2, 2]).sum() == 6 and lab[6, 6] not in (0, lab[2, 2])
    f = front_shape(m, min_size=5)
    assert f["n"] == 1 and f["blocks"] == 6 and f["aspect"] > 1 and f["largest_extent"] == (3, 2)
    assert front_shape(m)["n"] == 0  # too small
    contact = np.ones((8, 8), bool)
    contact[3:5, 3:5] = False
    edge, interior = edge_masks(contact)
    assert edge.sum() == 8 and not interior[2, 3] and interior[0, 0]


def test_time_left_from_the_rate_after_the_first_report():
    from springblock.paper.context import format_duration, time_left

    # 10 runs found in the cache at t = 0 (reported at once), then 2 runs every 30 s
    assert time_left(10, 0.0, 10, 50, 0.0) is None  # no rate yet
    assert time_left(10, 0.0, 12, 50, 30.0) == pytest.approx(38 * 15.0)
    assert time_left(10, 0.0, 50, 50, 600.0) == 0.0
    assert [format_duration(s) for s in (42, 420, 9000)] == ["42 s", "7 min", "2.5 h"]


def test_context_validation(tmp_path):
    from springblock.errors import ConfigError

    with pytest.raises(ConfigError):
        Context(tmp_path, size="huge")
    with pytest.raises(ConfigError):
        Context(tmp_path, realisations=0)
    ctx = Context(tmp_path, size="report", realisations=7)
    assert ctx.R(tiny=1, quick=2, report=3, full=4) == 7
    assert ctx.pick(tiny=1, quick=2, report=3, full=4) == 3


@pytest.mark.slow  # uses made: every recipe run at size 'tiny' (20-50 s)
def test_available_only_uses_finished_ensembles(made, tmp_path):
    import shutil

    from springblock.errors import ConfigError
    from springblock.studies.ensemble_io import load_ensemble

    out, _, _ = made
    with pytest.raises(ConfigError, match="available"):  # nothing finished in an empty folder
        load_all()["fig5a"].run(Context(tmp_path / "empty", size="tiny", quiet=True, available_only=True))
    copy = tmp_path / "copy"
    shutil.copytree(out / "ensembles", copy / "ensembles")
    for f in (copy / "ensembles").glob("*.nc"):  # one n_g = 2 ensemble "not finished yet"
        e = load_ensemble(f)
        # fig5a's (fig5a-dip keeps one of the same surface with exact stiffness beside it)
        if (
            e.spec.surface == {"pattern": "square_pillars", "n_g": 2, "n_p": 2}
            and e.spec.params.stiffness == "paper"
        ):
            f.unlink()
            first = copy / "ensembles" / "runs" / f"{e.spec.with_seed(e.seeds[0]).key()}.nc"
            (copy / "ensembles" / "runs" / f"{e.spec.with_seed(e.seeds[1]).key()}.nc").unlink()
            break
    else:
        pytest.fail("no square pillars n_g = 2 ensemble in the cache")
    # its first realisation is finished: an ensemble of R = 1 is made from the runs kept
    ctx1 = Context(copy, size="tiny", quiet=True, available_only=True, realisations=1)
    load_all()["fig5a"].run(ctx1)
    assert first.exists() and ctx1.runs_done == 0 and ctx1.missing == {}
    assert "n_g = n_p in [1, 2]; 1 realisations" in (copy / "fig5a" / "summary.txt").read_text()
    ctx = Context(copy, size="tiny", quiet=True, available_only=True)
    res = load_all()["fig5a"].run(ctx)
    assert ctx.runs_done == 0 and ctx.missing == {"fig5": ["square_pillars n_g=2"]}
    summary = (copy / "fig5a" / "summary.txt").read_text()
    assert "PARTIAL (--available): n_g = [2]" in summary and "n_g = n_p in [1]" in summary
    with xr.open_dataset(copy / "fig5a" / "fig5a.nc", engine="h5netcdf") as ds:
        assert not any("n_g=2" in c for c in ds["case"].values)
    assert res.checks
    for f in (copy / "ensembles").glob("*.nc"):  # leave out fig1a's gamma/omega = 0.5 ensemble
        e = load_ensemble(f)
        if e.spec.params.damping_ratio == pytest.approx(0.5):
            f.unlink()
            (copy / "ensembles" / "runs" / f"{e.spec.with_seed(e.seeds[0]).key()}.nc").unlink()
            break
    else:
        pytest.fail("no gamma/omega = 0.5 ensemble in the cache")
    with pytest.raises(ConfigError, match="not finished"):  # a recipe that needs every ensemble
        load_all()["fig1a"].run(ctx)


def test_fig5a_dip_shifts_a_mask_by_half_its_period(tmp_path):
    # grooves n_g = n_p = 2 on 8 blocks (two whole periods): half a period swaps contact and gap
    from springblock.paper.fig5_dip import shifted_mask
    from springblock.surface import from_spec

    table = shifted_mask(tmp_path, "transversal_grooves", 2, 8)
    grooves = from_spec({"pattern": "transversal_grooves", "n": 2}, 8, 8)
    assert np.array_equal(from_spec(table, 8, 8), ~grooves)
    pillars = from_spec(shifted_mask(tmp_path, "square_pillars", 2, 8), 8, 8)
    assert pillars.mean() == from_spec({"pattern": "square_pillars", "n": 2}, 8, 8).mean()
    assert not (pillars & from_spec({"pattern": "square_pillars", "n": 2}, 8, 8)).any()


@pytest.mark.slow  # uses made: every recipe run at size 'tiny' (20-50 s)
def test_fig5a_dip_keeps_every_runs_first_peak(made):
    # the first prominent maximum needs the series: it is written beside the per-realisation CSV,
    # one row per run, and is never above the largest value of mu before full detachment
    out, results, _ = made
    d = out / "fig5a-dip"
    with open(d / "fig5a-dip.csv", newline="") as fh:
        largest = {(r["case"], r["run_key"]): float(r["mu_s"]) for r in csv.DictReader(fh)}
    with open(d / "fig5a-dip_first_peak.csv", newline="") as fh:
        peaks = {(r["case"], r["run_key"]): float(r["mu_s_first_peak"]) for r in csv.DictReader(fh)}
    assert d / "fig5a-dip_first_peak.csv" in results["fig5a-dip"].files
    assert peaks.keys() == largest.keys() and len(peaks) >= 10
    assert all(0 < peaks[k] <= largest[k] for k in peaks)
