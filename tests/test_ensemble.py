"""Ensembles: statistics, normalisation, determinism across executors, files."""

from __future__ import annotations

import math

import numpy as np
import pytest
import xarray as xr

import springblock as sb
from springblock.errors import ConfigError
from springblock.studies.cache import RealisationCache
from springblock.studies.ensemble import EnsembleResult, check_comparable, run_ensemble, run_ensembles
from springblock.studies.ensemble_io import CSV_COLUMNS, load_ensemble, read_csv, save_ensemble, write_csv
from springblock.studies.executors import LocalExecutor, SerialExecutor
from springblock.studies.realisation import Realisation
from springblock.studies.stats import Ratio, Stat, difference, log_slope, mean_sem, ratio
from springblock.studies.tasks import RunSpec, realisation_seeds


def tiny_spec(surface="transversal_grooves:n=2", **kw) -> RunSpec:
    # A fast slider keeps the static phase short; two thousand kinetic steps define (mu_d)_M.
    base = dict(nx=8, ny=8, slider_velocity=5e-3, kinetic_duration=2e-5, seed=11)
    base.update(kw)
    return RunSpec(sb.Parameters(**base), surface)


def fake(seeds, mu_s, mu_d, spec=None) -> EnsembleResult:
    spec = spec or tiny_spec()
    reals = [
        Realisation(
            seed=s,
            run_key=f"k{s}",
            mu_s=a,
            mu_d=b,
            status_s="ok" if a is not None else "run too short: full detachment not reached",
            status_d="ok" if b is not None else "run too short: kinetic phase",
            mu=np.linspace(0, 1, 5 + k),
            slip=np.zeros(5 + k),
            sample_interval=1e-7,
        )
        for k, (s, a, b) in enumerate(zip(seeds, mu_s, mu_d))
    ]
    return EnsembleResult(spec=spec, base_seed=0, seeds=list(seeds), realisations=reals, case="fake")


# ----- statistics -----


def test_mean_sem_against_numpy():
    x = [0.71, 0.74, 0.69, 0.80, 0.77]
    m, s = mean_sem(x)
    assert m == pytest.approx(np.mean(x))
    assert s == pytest.approx(np.std(x, ddof=1) / np.sqrt(len(x)))
    assert math.isnan(mean_sem([0.5])[1]) and mean_sem([0.5])[0] == 0.5
    assert all(math.isnan(v) for v in mean_sem([]))


def test_undefined_coefficient_is_excluded_and_reported():
    e = fake([1, 2, 3, 4], [0.70, None, 0.74, 0.72], [0.50, 0.52, None, 0.51])
    s, d = e.mu_s, e.mu_d
    assert s.n == 3 and s.mean == pytest.approx(np.mean([0.70, 0.74, 0.72]))
    assert s.sem == pytest.approx(np.std([0.70, 0.74, 0.72], ddof=1) / np.sqrt(3))
    assert s.excluded == ((2, "run too short: full detachment not reached"),)
    assert d.n == 3 and [seed for seed, _ in d.excluded] == [3]
    text = e.summary()
    assert "excluded from (mu_s)_M: seed 2" in text and "excluded from (mu_d)_M: seed 3" in text
    assert "1 excluded" in s.format()
    assert np.isnan(e.mu_s_values[1]) and not np.isnan(e.mu_s_values[0])


def test_no_defined_value():
    s = Stat.of([None, None], [5, 6], ["a", "b"])
    assert s.n == 0 and math.isnan(s.mean) and len(s.excluded) == 2
    assert "undefined" in s.format()


def test_ratio_error_propagation_by_hand():
    r = ratio((2.0, 0.1), (4.0, 0.2))
    assert r.value == 0.5
    assert r.sem == pytest.approx(0.5 * math.sqrt(0.05**2 + 0.05**2))
    r = ratio((3.0, 0.3), (2.0, 0.0))
    assert r.value == 1.5 and r.sem == pytest.approx(0.15)
    assert math.isnan(ratio((1.0, 0.1), (0.0, 0.1)).value)


def test_difference_over_a_shared_reference_matches_monte_carlo():
    """Two patterns over the same smooth mean: the reference's error enters the difference once,
    scaled by the difference, as sampling the three means independently shows."""
    (ma, sa), (mb, sb), (m, s) = (0.62, 0.001), (0.61, 0.001), (0.76, 0.004)
    a, b = ratio((ma, sa), (m, s)), ratio((mb, sb), (m, s))
    d, se = difference(a, b)
    rng = np.random.default_rng(5)
    A, B, M = (rng.normal(mu, sd, 400_000) for mu, sd in ((ma, sa), (mb, sb), (m, s)))
    assert d == pytest.approx(np.mean(A / M - B / M), abs=1e-5)
    assert se == pytest.approx(np.std(A / M - B / M), rel=0.02)
    assert se < 0.5 * math.hypot(a.sem, b.sem)  # the old rule counted the reference's error twice
    # different references: independent errors, as before
    c = ratio((mb, sb), (m, 0.003))
    assert difference(a, c)[1] == pytest.approx(math.hypot(a.sem, c.sem))
    # a ratio against a fixed number (the smooth level 1) keeps its whole error
    assert difference(a, Ratio(1.0, 0.0))[1] == pytest.approx(a.sem)


def test_normalised_by_smooth_ensemble():
    seeds = [1, 2, 3]
    pat = fake(seeds, [0.6, 0.62, 0.64], [0.55, 0.56, 0.57])
    smo = fake(seeds, [0.78, 0.80, 0.82], [0.50, 0.50, 0.50], spec=tiny_spec("smooth"))
    r = pat.normalised(smo, "mu_s")
    m1, s1 = mean_sem([0.6, 0.62, 0.64])
    m2, s2 = mean_sem([0.78, 0.80, 0.82])
    assert r.value == pytest.approx(m1 / m2)
    assert r.sem == pytest.approx(m1 / m2 * math.hypot(s1 / m1, s2 / m2))
    rd = pat.normalised(smo, "mu_d")
    assert rd.value == pytest.approx(0.56 / 0.5) and rd.sem == pytest.approx(
        0.56 / 0.5 * (0.01 / np.sqrt(3)) / 0.56
    )


def test_normalisation_needs_same_mesh_and_seeds():
    a = fake([1, 2], [0.6, 0.7], [0.5, 0.5])
    with pytest.raises(ConfigError, match="realisations"):
        check_comparable(a, fake([1, 3], [0.6, 0.7], [0.5, 0.5]))
    with pytest.raises(ConfigError, match="mesh"):
        check_comparable(a, fake([1, 2], [0.6, 0.7], [0.5, 0.5], spec=tiny_spec(nx=10)))


# ----- running -----


@pytest.fixture(scope="module")
def serial():
    return run_ensemble(tiny_spec(), 3, executor=SerialExecutor())


def test_seeds_and_order(serial):
    assert serial.seeds == realisation_seeds(11, 3)
    assert [r.seed for r in serial.realisations] == serial.seeds
    assert serial.mu_s.n == 3 and serial.mu_d.n == 3
    assert len(set(serial.mu_s_values)) == 3  # new coefficients each realisation


@pytest.mark.parametrize("start_method", ["spawn", "fork", None])
def test_same_base_seed_same_results_across_executors(serial, start_method):
    ex = LocalExecutor(2, start_method=start_method)
    try:
        local = run_ensemble(tiny_spec(), 3, executor=ex)
        other = run_ensemble(tiny_spec(), 3, base_seed=12, executor=ex)
    finally:
        ex.close()
    assert local.seeds == serial.seeds
    assert np.array_equal(local.mu_s_values, serial.mu_s_values)
    assert np.array_equal(local.mu_d_values, serial.mu_d_values)
    assert np.array_equal(local.padded("mu"), serial.padded("mu"), equal_nan=True)
    assert np.array_equal(local.padded("slip"), serial.padded("slip"), equal_nan=True)
    assert other.seeds != serial.seeds
    assert not np.array_equal(other.mu_s_values, serial.mu_s_values)


def test_fork_only_when_safe():
    import threading

    from springblock.studies.executors import fork_is_safe

    stop = threading.Event()
    t = threading.Thread(target=stop.wait)
    t.start()
    try:
        assert not fork_is_safe()  # another thread could hold a lock at the fork
        ex = LocalExecutor(1)
        try:
            assert dict(ex.imap(abs, [-3])) == {0: 3}
            assert ex.started_with == "spawn"
        finally:
            ex.close()
    finally:
        stop.set()
        t.join()
    with pytest.raises(ConfigError, match="start_method"):
        LocalExecutor(2, start_method="thread")


def _worker_kernel(_):
    from springblock.engine import run as engine

    engine.PARALLEL_MIN_BLOCKS = 1  # this worker's copy: every mesh would be "large"
    return engine.Run(sb.Parameters(nx=8, ny=8, duration=1e-7)).parallel


def test_workers_run_the_serial_kernel():
    # a forked worker inherits this process's Numba configuration, a spawned one is told
    # NUMBA_NUM_THREADS=1: both must default to the serial kernel whatever the mesh size
    for method in ("fork", "spawn"):
        ex = LocalExecutor(1, start_method=method)
        try:
            assert dict(ex.imap(_worker_kernel, [0])) == {0: False}
        finally:
            ex.close()


def test_batch_shares_realisations():
    class Recording(SerialExecutor):
        def imap(self, fn, items):
            items = list(items)
            self.seen = [i.params.seed for i in items]
            return super().imap(fn, items)

    ex = Recording()
    a, b = run_ensembles([tiny_spec("smooth"), tiny_spec()], 2, base_seed=5, executor=ex)
    assert a.seeds == b.seeds == realisation_seeds(5, 2)
    assert ex.seen == a.seeds + b.seeds
    a.normalised(a, "mu_s")  # comparable with itself
    assert b.normalised(a, "mu_s").value == pytest.approx(b.mu_s.mean / a.mu_s.mean)


def test_realisation_cache_resumes_and_grows(serial, tmp_path):
    class Recording(SerialExecutor):
        seen: list = []

        def imap(self, fn, items):
            items = list(items)
            self.seen = self.seen + [i.params.seed for i in items]
            return super().imap(fn, items)

    cache = RealisationCache(tmp_path / "runs")
    ex = Recording()
    two = run_ensemble(tiny_spec(), 2, executor=ex, cache=cache)
    assert ex.seen == realisation_seeds(11, 2) and len(list(cache.folder.glob("*.nc"))) == 2
    (cache.folder / f"{tiny_spec().with_seed(two.seeds[1]).key()}.nc").write_bytes(b"truncated")
    grown = run_ensemble(tiny_spec(), 3, executor=ex, cache=cache)  # R 2 -> 3
    # the readable run is reused, the damaged one and the new one are run
    assert ex.seen == realisation_seeds(11, 2) + realisation_seeds(11, 3)[1:]
    assert grown.seeds == serial.seeds
    # the same numbers as the 3 realisations run in one go, whether each came from the cache or not
    assert np.array_equal(grown.mu_s_values, serial.mu_s_values)
    assert np.array_equal(grown.mu_d_values, serial.mu_d_values)
    assert np.array_equal(grown.padded("mu"), serial.padded("mu"), equal_nan=True)
    assert np.array_equal(grown.padded("slip"), serial.padded("slip"), equal_nan=True)
    again = run_ensemble(tiny_spec(), 3, executor=ex, cache=cache)
    assert len(ex.seen) == 4 and np.array_equal(again.mu_s_values, serial.mu_s_values)  # nothing rerun


def test_failed_task_is_recorded_not_averaged():
    class Flaky(SerialExecutor):
        def imap(self, fn, items):
            for i, out in super().imap(fn, items):
                yield i, (RuntimeError("worker exploded") if i == 1 else out)

    e = run_ensemble(tiny_spec(), 3, executor=Flaky())
    assert e.mu_s.n == 2
    ((seed, why),) = e.mu_s.excluded
    assert seed == e.seeds[1] and "worker exploded" in why


# ----- files -----


def test_netcdf_and_csv_round_trip(serial, tmp_path):
    path = save_ensemble(serial, tmp_path / "ens.nc")
    with xr.open_dataset(path, engine="h5netcdf") as ds:
        assert ds.sizes["realisation"] == 3
        assert ds["mu"].dims == ("realisation", "time")
        assert ds["mu"].attrs["units"] == "1" and ds["time"].attrs["units"] == "s"
        assert ds.attrs["base_seed"] == 11 and ds.attrs["realisations"] == 3
        assert "springblock_version" in ds.attrs and "param_pressure_units" in ds.attrs
        assert list(ds["seed"].values) == serial.seeds
        T = ds.sizes["time"]
        assert T == max(len(r.mu) for r in serial.realisations)
    back = load_ensemble(path)
    assert back.spec.key() == serial.spec.key() and back.seeds == serial.seeds
    assert np.array_equal(back.mu_s_values, serial.mu_s_values)
    assert np.array_equal(back.padded("mu"), serial.padded("mu"), equal_nan=True)
    assert back.mu_s == serial.mu_s and back.mu_d == serial.mu_d
    assert [r.status_s for r in back.realisations] == [r.status_s for r in serial.realisations]

    csv_path = write_csv([serial], tmp_path / "ens.csv")
    header = csv_path.read_text().splitlines()[0].split(",")
    assert tuple(header) == CSV_COLUMNS
    rows = read_csv(csv_path)
    assert [r["seed"] for r in rows] == serial.seeds
    assert [r["mu_s"] for r in rows] == list(serial.mu_s_values)
    assert all(r["pattern"] == "transversal_grooves" and r["sizes"] == "n_g=2;n_p=2" for r in rows)
    assert all(r["nx"] == 8 and r["sliding_angle_deg"] == 0.0 for r in rows)
    assert [r["run_key"] for r in rows] == [tiny_spec().with_seed(s).key() for s in serial.seeds]


def test_padding_with_nan(tmp_path):
    e = fake([1, 2, 3], [0.7, 0.7, 0.7], [0.5, 0.5, 0.5])
    mu = e.padded("mu")
    assert mu.shape == (3, 7)
    assert np.isnan(mu[0, 5:]).all() and not np.isnan(mu[2]).any()
    back = load_ensemble(save_ensemble(e, tmp_path / "f.nc"))
    assert [len(r.mu) for r in back.realisations] == [5, 6, 7]
    assert [list(r.mu) for r in back.realisations] == [list(r.mu) for r in e.realisations]
    rows = read_csv(write_csv([e, e], tmp_path / "f.csv"))
    assert [r["seed"] for r in rows] == [1, 2, 3, 1, 2, 3] and {r["case"] for r in rows} == {"fake"}


def test_bad_realisations():
    with pytest.raises(ConfigError):
        run_ensemble(tiny_spec(), 0, executor=SerialExecutor())


def test_late_kinetic_statistics():
    e = fake([1, 2], [0.7, 0.7], [0.5, 0.5])
    mus = [np.array([0, 0.2, 0.4, 0.8, 0.3, 0.5, 0.6, 0.4, 0.5, 0.7]), np.arange(10) / 10.0]
    for r, mu in zip(e.realisations, mus):
        r.mu, r.slip, r.t_full = mu, mu / 2, 2e-7
    sd, mx = e.late_kinetic()
    # kinetic phase from sample 2 (t_full / 1e-7); its second half from sample 2 + 8 // 2 = 6
    assert sd.mean == pytest.approx(np.mean([np.std(m[6:]) for m in mus]))
    assert mx.mean == pytest.approx(np.mean([np.max(m[6:]) / 2 for m in mus]))
    e.realisations[1].t_full = None
    sd, _ = e.late_kinetic()
    assert sd.n == 1 and [s for s, _ in sd.excluded] == [2]


def test_log_slope_of_points_on_a_line():
    Ns = [10, 20, 40, 80]
    pts = [(N, Stat(0.8 - 0.02 * math.log(N), 0.001, 4)) for N in Ns]
    b, sb = log_slope(pts)
    assert b == pytest.approx(-0.02, rel=1e-9)
    x = np.log(Ns)
    assert sb == pytest.approx(0.001 / math.sqrt(np.sum((x - x.mean()) ** 2)))
    # a point without an error carries no weight; one usable point gives no slope
    b, sb = log_slope(pts[:1] + [(20, Stat(5.0, math.nan, 1))])
    assert math.isnan(b) and math.isnan(sb)


def test_difference_of_plain_pairs():
    assert difference((0.5, 0.03), (0.2, 0.04)) == (pytest.approx(0.3), pytest.approx(0.05))


def test_kinetic_statistics_and_static_rise_of_a_series():
    from springblock.observe.friction_curve import first_slip_time, kinetic_statistics, static_rise_linearity

    dt = 1e-6
    t = np.arange(10) * dt
    mu = np.array([0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.4, 0.45, 0.35, 0.4])
    slip = np.array([0, 0, 0, 0.1, 0.2, 0.5, 0.9, 0.3, 0.1, 0.2])
    kin = kinetic_statistics(t, mu, slip, 6 * dt)
    assert kin.mu_sd == pytest.approx(np.std([0.4, 0.45, 0.35, 0.4]))
    assert kin.slip_max == 0.9 and kin.slip_mean == pytest.approx(0.375)
    assert kinetic_statistics(t, mu, slip, None) is None
    assert kinetic_statistics(t, mu, slip, 9 * dt) is None  # a single sample after full detachment
    # mu rises linearly up to the peak at t = 5 dt: R^2 = 1 over [0, 0.9 t_peak]
    assert static_rise_linearity(mu, dt, 5 * dt) == pytest.approx(1.0)
    bent = mu.copy()
    bent[:5] = [0.0, 0.3, 0.35, 0.38, 0.4]
    assert static_rise_linearity(bent, dt, 5 * dt) < 0.9
    assert static_rise_linearity(mu, dt, 2 * dt) is None  # fewer than three samples
    assert first_slip_time(t, slip) == 3 * dt and first_slip_time(t, np.zeros(10)) == 0.0


def test_a_surface_that_does_not_fit_is_refused_before_any_run(tmp_path):
    """run_ensembles checks every spec's surface before it runs anything: no run of the batch is
    computed (none reaches the cache) when one surface does not fit its mesh."""
    from springblock.model.params import Parameters

    p = Parameters(nx=8, ny=8, kinetic_duration=2e-5)
    good = RunSpec(p, "smooth")
    bad = RunSpec(p, {"pattern": "tread", "n_g": 2, "n_p": 2, "n_d": 8, "n_in": 1})
    cache = RealisationCache(tmp_path / "runs")
    with pytest.raises(ConfigError, match="n_d"):
        run_ensembles([good, bad], 2, cache=cache)
    assert cache.stored == 0 and not list((tmp_path / "runs").glob("*.nc"))
