"""Polar scans of composite surfaces: the maps reach the run at every angle, the symmetries that a
deterministic map keeps or breaks, their record in the files and the command line."""

from __future__ import annotations

import json

import numpy as np
import pytest
import xarray as xr

import springblock as sb
from springblock.cli import main
from springblock.errors import ConfigError
from springblock.studies.executors import SerialExecutor
from springblock.studies.polar import polar_scan, polar_specs
from springblock.studies.tasks import execute

# As in test_polar: a 10 x 10 mesh, a fast slider, a short kinetic phase (about 0.05 s a run).
TINY = dict(nx=10, ny=10, slider_velocity=5e-3, kinetic_duration=2e-5, seed=11)
NO_SPREAD = dict(mu_s_sd=0.0, mu_d_sd=0.0)
# Mirror images agree to rounding only (the slider direction of the rounded radians, the order of
# the sums): see test_polar.MIRROR_RTOL.
MIRROR_RTOL = 1e-12
# Static thresholds graded across the slider's path: constant along x, rising along y.
ALONG_Y = {"mu_s_mean": {"gradient": "y", "range": [0.7, 1.3]}}
ALONG_X = {"mu_s_mean": {"gradient": "x", "range": [0.7, 1.3]}}
# Stronger thresholds on a band of columns in the middle of a 10 x 10 mesh: 0.9 elsewhere.
SYMMETRIC_BAND = {"mu_s_mean": {"band": "x", "from": 3, "to": 7, "value": 1.3, "else": 0.9}}


def scan(angles, maps, R=1, pattern="smooth", **kw):
    params = sb.Parameters(**{**TINY, **kw})
    return polar_scan(pattern, angles, params=params, realisations=R, maps=maps, executor=SerialExecutor())


def by_angle(res):
    return {a: (s.mean, d.mean) for a, s, d in zip(res.angles, res.mu_s, res.mu_d)}


def test_every_angle_runs_with_the_maps():
    # The coefficients at each angle are those of that angle's run made directly with the maps,
    # and not those of the same scan without them.
    res = scan("0,90", ALONG_X, R=2)
    plain = scan("0,90", None, R=2)
    for a, e, e0 in zip(res.angles, res.ensembles, plain.ensembles):
        spec = e.spec.with_seed(e.seeds[1])
        assert spec.params.sliding_angle == a and spec.maps == sb.Maps(**ALONG_X)
        direct = execute(spec)
        assert e.mu_s_values[1] == direct.mu_s and e.mu_d_values[1] == direct.mu_d
        assert e.realisations[1].run_key != e0.realisations[1].run_key
        assert abs(e.mu_s.mean - e0.mu_s.mean) > 1e-3


def test_a_mirror_symmetric_map_keeps_the_mirror_symmetry_about_90_degrees():
    # theta -> 180 - theta is the mirror i -> nx - 1 - i. A smooth surface whose thresholds are
    # higher on the columns 3 ... 6 of 0 ... 9 is symmetric under it, so the deterministic runs
    # agree. The kinetic phase amplifies the rounding differences of the mirrored sums: seen
    # 1e-11 in (mu_d)_M, hence its wider tolerance.
    res = by_angle(scan("0:180:30", SYMMETRIC_BAND, **NO_SPREAD))
    for a in (0.0, 30.0, 60.0):
        assert res[a][0] == pytest.approx(res[180.0 - a][0], rel=MIRROR_RTOL, abs=0)
        assert res[a][1] == pytest.approx(res[180.0 - a][1], rel=1e-9, abs=0)
    assert abs(res[0.0][0] - res[60.0][0]) > 1e-4  # the angle matters: the equalities say something


def test_a_map_graded_along_y_keeps_the_static_peak_symmetric():
    # Thresholds graded along y only are symmetric under i -> nx - 1 - i too; the static peak is
    # then mirror-exact. (mu_d)_M is not compared: with a threshold on every row different, the
    # kinetic phase is chaotic (an angle changed by 1e-11 deg moves (mu_d)_M by 2e-3).
    res = by_angle(scan("0:180:30", ALONG_Y, **NO_SPREAD))
    for a in (0.0, 30.0, 60.0):
        assert res[a][0] == pytest.approx(res[180.0 - a][0], rel=MIRROR_RTOL, abs=0)


def test_the_files_record_the_maps(tmp_path):
    res = scan("0,90", ALONG_X)
    assert res.maps == sb.Maps(**ALONG_X)
    assert res.description.endswith("with maps of mu_s_mean")
    res.write(tmp_path, plot=False)
    with xr.open_dataset(tmp_path / "polar.nc", engine="h5netcdf") as ds:
        assert sb.Maps.from_fingerprint(json.loads(ds.attrs["maps"])) == res.maps
        assert "gradient" in ds.attrs["maps_description"]
    assert "map mu_s_mean: " in (tmp_path / "summary.txt").read_text()
    # a scan without maps writes no such attributes
    scan("0", None).write(tmp_path / "plain", plot=False)
    with xr.open_dataset(tmp_path / "plain" / "polar.nc", engine="h5netcdf") as ds:
        assert "maps" not in ds.attrs


def test_maps_that_do_not_fit_are_refused_before_anything_runs():
    params = sb.Parameters(**TINY)
    with pytest.raises(ConfigError, match="maps.youngs_modulus"):
        polar_specs("smooth", "0,90", params=params, maps={"youngs_modulus": -1.0})
    with pytest.raises(ConfigError, match="maps.pressure"):
        polar_specs("smooth", "0,90", params=params, maps={"pressure": np.ones((4, 4))})


def test_command_takes_the_maps_of_the_configuration(tmp_path, capsys):
    config = tmp_path / "composite.toml"
    config.write_text(
        "[mesh]\nn = 8\n[load]\nslider_velocity = 5e-3\n[run]\nkinetic_duration = 2e-5\n"
        '[surface]\npattern = "square_pillars"\nn = 2\n'
        '[maps]\nyoungs_modulus = {regions = {contact = "20 MPa", free = "5 MPa"}}\n'
    )
    out = tmp_path / "scan"
    # without SURFACE: the configuration's surface
    args = ["polar", "--angles", "0,90", "--config", str(config)]
    assert main([*args, "--workers", "1", "--no-progress", "--out", str(out)]) == 0
    assert "with maps of youngs_modulus" in capsys.readouterr().out
    with xr.open_dataset(out / "polar.nc", engine="h5netcdf") as ds:
        assert "regions" in ds.attrs["maps"] and ds.attrs["param_nx"] == 8
        assert json.loads(ds.attrs["surface"]) == {"pattern": "square_pillars", "n_g": 2, "n_p": 2}
    # SURFACE replaces it, and the maps' regions follow the new surface: other runs
    other = tmp_path / "grooves"
    assert main([*args, "transversal_grooves:n=2", "--workers", "1", "--quiet", "--out", str(other)]) == 0
    with xr.open_dataset(other / "polar.nc", engine="h5netcdf") as ds:
        assert json.loads(ds.attrs["surface"])["pattern"] == "transversal_grooves"
    # a bad map given on the command line: one line, exit status 2, nothing written
    bad = tmp_path / "bad"
    assert main([*args, "--set", "maps.density=-3", "--out", str(bad)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "maps.density" in err
    assert not bad.exists()
