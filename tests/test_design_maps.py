"""Material maps in a design space (``maps.<name>`` keys, studies/design_maps.py): families read
into dimensions and their errors, points resolved into the maps written by hand, searches whose
answer is known without the search (a uniform map is its scalar parameter, bit for bit), invalid
maps as failed trials, best.toml with its [maps] table run as it is, and a search resumed. Tiny
meshes (6 x 6), a fast slider: a run takes a fraction of a second."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest

from helpers import one_line_error
from springblock.cli import main
from springblock.errors import ConfigError
from springblock.model import config as cfg
from springblock.model.maps import Maps
from springblock.model.params import Parameters, flatten_config
from springblock.observe.result import Result
from springblock.studies.design import open_study, run_design
from springblock.studies.design_io import trial_columns, write_design
from springblock.studies.design_maps import MapChoices
from springblock.studies.design_space import parse_space
from springblock.studies.design_spec import load_design
from springblock.studies.ensemble import run_ensembles
from springblock.studies.executors import SerialExecutor
from springblock.studies.tasks import RunSpec, execute

FAST = dict(nx=6, ny=6, slider_velocity=5e-3, kinetic_duration=2e-5, seed=0)
BASE = """
[design.base.mesh]
n = 6
[design.base.load]
slider_velocity = "5e-3 m/s"
[design.base.run]
kinetic_duration = "2e-5 s"
"""
MAX_MU_S = '[[design.objective]]\nmeasure = "mu_s"\ndirection = "maximize"\n'
GRID = 'sampler = "grid"\nconfirm_best = 1'


def design_file(tmp_path: Path, head: str, space: str, base: str = "", name: str = "d.toml") -> Path:
    path = tmp_path / name
    text = f"[design]\n{head}\n{BASE}\n{base}\n{MAX_MU_S}\n[design.space]\n{space}\n"
    path.write_text(text, encoding="utf-8")
    return path


def space_of(table, base_maps=None, n=8, surface=None):
    return parse_space(
        table,
        flatten_config({"mesh": {"n": n}}),
        surface or {"pattern": "smooth"},
        Path.cwd(),
        "design.space",
        Maps.from_table(base_maps),
    )


def rows(path: Path) -> list[dict[str, str]]:
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def scalar_runs(values, R, surface="smooth"):
    """(mu_s)_M (mean, sem) of the runs with the scalar mu_s_mean = v, for each v: no map at all."""
    specs = [RunSpec(Parameters(**FAST, mu_s_mean=v), surface) for v in values]
    ens = run_ensembles(specs, R, executor=SerialExecutor())
    return {v: (e.mu_s.mean, e.mu_s.sem) for v, e in zip(values, ens)}


# ----- reading families -----


def test_each_ranged_leaf_is_a_dimension_named_by_its_place():
    space = space_of(
        {
            "maps.youngs_modulus": {
                "regions": {"contact": {"float": [1, 20], "unit": "MPa"}, "free": "10 MPa"}
            },
            "maps": {"mu_s_mean": {"gradient": "x", "range": [{"float": [0.5, 1.0]}, {"float": [0.5, 1.0]}]}},
            "maps.pressure": {"band": "y", "from": {"int": [0, 3]}, "to": 6, "value": 2.0, "else": 1.0},
            "maps.density": ["2000 kg/m^3", {"gradient": "x", "range": [1000, 3000]}],
            "maps.mu_d_mean": {"gradient": "y", "range": [0.3, 0.4]},  # no range: one map
            "maps.mu_d_sd": {"gradient": "y", "range": [{"choices": [0.01, 0.02]}, 0.03]},
            "load.sliding_angle": [0, 90],
        }
    )
    dims = {d.name: d for d in space.dims}
    assert list(dims) == [
        "maps.youngs_modulus.regions.contact",
        "maps.mu_s_mean.range.0",
        "maps.mu_s_mean.range.1",
        "maps.pressure.from",
        "maps.density",
        "maps.mu_d_mean",
        "maps.mu_d_sd.range.0",
        "load.sliding_angle",
    ]
    assert dims["maps.youngs_modulus.regions.contact"].column == "maps.youngs_modulus.regions.contact [MPa]"
    assert {d.key for d in space.dims if d.role == "map"} == {
        "youngs_modulus",
        "mu_s_mean",
        "pressure",
        "density",
        "mu_d_mean",
        "mu_d_sd",
    }
    fixed = dims["maps.mu_d_mean"].kind
    assert isinstance(fixed, MapChoices) and len(fixed.values) == 1  # a family without ranges: one choice
    assert dims["maps.pressure.from"].kind.grid() == [0, 1, 2, 3]
    assert dims["maps.mu_d_sd.range.0"].kind.grid() == [0.01, 0.02]
    point = space.first_point(last=True)
    assert space.maps_of(point).mu_d_sd == {"gradient": "y", "range": [0.02, 0.03]}
    described = "\n".join(space.describe())
    assert "maps.youngs_modulus = {regions = {contact = <maps.youngs_modulus.regions.contact>" in described


def test_a_point_is_its_family_with_the_values_put_in_by_hand():
    space = space_of(
        {
            "maps.youngs_modulus": {
                "regions": {"contact": {"float": [1, 20], "unit": "MPa"}, "free": "10 MPa"}
            },
            "maps.mu_s_mean": {"gradient": "x", "range": [{"float": [0.5, 1.0]}, {"float": [0.5, 1.0]}]},
            "maps.pressure": {
                "band": "y",
                "from": {"int": [0, 3]},
                "to": {"int": [4, 8]},
                "value": 2,
                "else": 1,
            },
            "maps.density": ["2000 kg/m^3", {"gradient": "x", "range": [1000, 3000]}],
        },
        base_maps={"mu_d_sd": 0.02, "mu_s_mean": 0.9},  # the first kept, the second replaced
        surface={"pattern": "square_pillars", "n": 2},
    )
    point = {
        "maps.youngs_modulus.regions.contact": 7.5,
        "maps.mu_s_mean.range.0": 0.6,
        "maps.mu_s_mean.range.1": 0.95,
        "maps.pressure.from": 2,
        "maps.pressure.to": 5,
        "maps.density": '{gradient = "x", range = [1000, 3000]}',
    }
    spec = space.resolve(point, seed=7)
    assert spec.maps == Maps(
        youngs_modulus={"regions": {"contact": 7.5e6, "free": 10e6}},
        mu_s_mean={"gradient": "x", "range": [0.6, 0.95]},
        pressure={"band": "y", "from": 2, "to": 5, "value": 2.0, "else": 1.0},
        density={"gradient": "x", "range": [1000.0, 3000.0]},
        mu_d_sd=0.02,
    )
    arrays = spec.maps.resolve(8, 8, spec.contact())
    assert np.allclose(arrays["mu_s_mean"][:, 0], np.linspace(0.6, 0.95, 8))
    assert set(np.unique(arrays["youngs_modulus"][spec.contact()])) == {7.5e6}
    assert list(arrays["pressure"][0]) == [1, 1, 2, 2, 2, 1, 1, 1]
    other = space.resolve({**point, "maps.density": "2000 kg/m^3"}, seed=7)
    assert other.maps.density == 2000.0 and other.key() != spec.key()
    assert space.resolve(point, seed=7).key() == spec.key()  # maps enter the run key


BAD = [
    (
        '"maps.stiffness" = ["5 MPa"]',
        "",
        "design.space.maps.stiffness: no map of this name; allowed: youngs_modulus",
    ),
    ('"maps.mu_s_mean.x" = [1.0]', "", "expected maps.<name>"),
    ('"maps.mu_s_mean" = {float = [1.2, 0.3]}', "", "is empty"),
    ('"maps.mu_s_mean" = {float = [0.3, 1.2], size = 2}', "", "unknown option of float values"),
    ('"maps.mu_s_mean" = []', "", "non-empty list of maps"),
    ('"maps.mu_s_mean" = [0.5, 0.5]', "", "given twice"),
    ('"maps.mu_s_mean" = [true]', "", "a constant or a map table"),
    ('"maps.mu_s_mean" = [{gradient = "x", range = [{float = [0, 1]}, 1]}]', "", "a choice is one map"),
    ('"maps.youngs_modulus" = {regions = {contact = {float = [1, 2]}}}', "", "(both)"),
    ('"maps.youngs_modulus" = {regions = {contact = {float = [1, 2]}, free = "5 K"}}', "", "regions.free"),
    (
        '"maps.mu_s_mean" = {float = [-1, 1.2]}',
        "",
        "the value -1.0 gives no valid map: maps.mu_s_mean: must be >= 0",
    ),
    (
        '"maps.mu_s_mean" = {band = "y", from = {int = [0, 9]}, to = 10, value = 1, else = 0.5}',
        "",
        "maps.mu_s_mean.from: the value 9 gives no valid map",
    ),
    (
        '"load.sliding_angle" = [0, 90]',
        '[design.base.maps]\nyoungs_modulus = "-5 MPa"',
        "no point tried has valid maps",
    ),
    ('"load.sliding_angle" = [0, 90]', "[design.base.maps]\nstiffness = 1", "design.base.maps.stiffness"),
]


@pytest.mark.parametrize("space, base, words", BAD, ids=[b[2][:40] for b in BAD])
def test_bad_map_keys_are_one_line_and_exit_2(tmp_path, capsys, space, base, words):
    path = design_file(tmp_path, "", space, base)
    out = tmp_path / "out"
    assert main(["design", str(path), "--out", str(out), "--dry-run"]) == 2
    assert words in one_line_error(capsys.readouterr().err)
    assert not out.exists()


def test_a_family_without_ranges_is_one_constant_choice():
    space = space_of({"maps.youngs_modulus": "5 MPa"})
    (dim,) = space.dims
    assert dim.kind.grid() == ["5 MPa"]
    assert space.points() == [{"maps.youngs_modulus": "5 MPa"}]
    assert space.resolve(space.points()[0]).maps == Maps(youngs_modulus=5e6)


# ----- searches -----


@pytest.fixture(scope="module")
def constant(tmp_path_factory):
    """A grid search of max (mu_s)_M over a constant map mu_s_mean in 0.3 ... 1.2, smooth 6 x 6:
    (design file, output folder, result)."""
    tmp = tmp_path_factory.mktemp("constant")
    head = f"trials = 10\nrealisations = 2\nconfirm_realisations = 2\n{GRID}"
    path = design_file(tmp, head, '"maps.mu_s_mean" = {float = [0.3, 1.2], step = 0.3}')
    out = tmp / "out"
    result = run_design(load_design(path), out, executor=SerialExecutor())
    write_design(result, out, plot=False)
    return path, out, result


def test_a_constant_family_finds_the_top_of_its_range(constant):
    """A uniform map is its scalar parameter bit for bit: every trial's (mu_s)_M is that of runs
    with mu_s_mean = v and no map, it grows with v, and the best design is the top of the range."""
    _, _, result = constant
    assert result.stopped == "exhausted"
    values = [0.3, 0.6, 0.9, 1.2]
    truth = scalar_runs(values, 2)
    got = {t.point["maps.mu_s_mean"]: t.measures["mu_s"] for t in result.evaluated}
    assert got == truth
    means = [truth[v][0] for v in values]
    assert means == sorted(means) and means[-1] > 2 * means[0]  # (mu_s)_M follows mu_s_mean
    assert result.best is not None and result.best.point == {"maps.mu_s_mean": 1.2}
    assert result.best.spec.maps == Maps(mu_s_mean=1.2)


def test_best_toml_holds_the_maps_and_runs_as_the_design(constant, tmp_path, capsys):
    path, out, result = constant
    spec = load_design(path)
    table = rows(out / "trials.csv")
    assert list(table[0]) == trial_columns(spec) and "maps.mu_s_mean" in table[0]
    assert sorted(float(r["maps.mu_s_mean"]) for r in table if r["state"] == "complete") == [
        0.3,
        0.6,
        0.9,
        1.2,
    ]
    text = (out / "best.toml").read_text()
    assert "[maps]" in text and "mu_s_mean = 1.2" in text
    rc = cfg.load(out / "best.toml")
    assert rc.maps == Maps(mu_s_mean=1.2)
    (best,) = [r for r in rows(out / "confirmed.csv") if r["best"] == "true"]
    assert RunSpec(rc.params, rc.surface, maps=rc.maps).key() == best["design"]
    capsys.readouterr()
    assert main(["run", str(out / "best.toml"), "--out", str(tmp_path / "run"), "--quiet"]) == 0
    ran = Result.load(tmp_path / "run" / "result.nc")
    # the same run as the scalar mu_s_mean = 1.2 without a map, at best.toml's seed (the base seed)
    alone = execute(RunSpec(Parameters(**{**FAST, "seed": rc.params.seed}, mu_s_mean=1.2), "smooth"))
    assert ran.coefficients.mu_s == alone.coefficients.mu_s
    assert ran.coefficients.mu_d == alone.coefficients.mu_d
    assert "mu_s_mean" in ran.maps


def test_a_regions_family_finds_the_top_on_the_pillars(tmp_path):
    """mu_s_mean on the pillars in a range, a constant between them: the blocks between pillars
    carry no load, so each design is, bit for bit, the pillars with the scalar mu_s_mean of its
    contact value."""
    space = '"maps.mu_s_mean" = {regions = {contact = {float = [0.4, 1.2], step = 0.4}, free = 0.2}}'
    base = '[design.base.surface]\npattern = "square_pillars"\nn = 2'
    path = design_file(
        tmp_path, f"trials = 5\nrealisations = 2\nconfirm_realisations = 2\n{GRID}", space, base
    )
    result = run_design(load_design(path), tmp_path / "out", executor=SerialExecutor())
    key = "maps.mu_s_mean.regions.contact"
    got = {t.point[key]: t.measures["mu_s"] for t in result.evaluated}
    truth = scalar_runs([0.4, 0.8, 1.2], 2, surface="square_pillars:n=2")
    assert sorted(got) == [0.4, 0.8, 1.2]
    assert got == truth
    assert result.best is not None and result.best.point == {key: 1.2}


def test_invalid_maps_are_failed_trials_with_their_reason(tmp_path):
    """A band needs to > from: the points where it is not are invalid (by hand: 3 of the 9), and
    every other is evaluated."""
    space = (
        '"maps.mu_s_mean" = {band = "y", from = {int = [0, 2]}, to = {int = [1, 3]}, value = 1.2, else = 0.6}'
    )
    head = 'trials = 20\nrealisations = 1\nconfirm_realisations = 1\nsampler = "grid"'
    result = run_design(
        load_design(design_file(tmp_path, head, space)), tmp_path / "out", executor=SerialExecutor()
    )
    assert result.stopped == "exhausted"
    by = {(t.point["maps.mu_s_mean.from"], t.point["maps.mu_s_mean.to"]): t for t in result.trials}
    assert len(by) == 9
    for (a, b), t in by.items():
        assert t.state == ("complete" if b > a else "invalid"), (a, b)
        if b <= a:
            assert t.reason.startswith("maps.mu_s_mean.to: must be > from")


def test_a_map_of_the_wrong_shape_is_an_invalid_trial(tmp_path):
    np.save(tmp_path / "E.npy", np.full((6, 6), 1e7))
    base = '[design.base.maps]\nyoungs_modulus = {file = "E.npy"}'
    head = 'trials = 5\nrealisations = 1\nconfirm_realisations = 1\nsampler = "grid"'
    path = design_file(tmp_path, head, '"mesh.n" = [6, 8]', base)
    result = run_design(load_design(path), tmp_path / "out", executor=SerialExecutor())
    by = {t.point["mesh.n"]: t for t in result.trials}
    assert by[6].state == "complete" and by[8].state == "invalid"
    assert "maps.youngs_modulus.file" in by[8].reason and "(8, 8)" in by[8].reason


class DyingExecutor(SerialExecutor):
    """Runs tasks in this process and raises KeyboardInterrupt (Ctrl-C) after ``after`` of them."""

    def __init__(self, after: int):
        self.after = after
        self.done = 0

    def imap(self, fn, items):
        for i, out in super().imap(fn, items):
            if self.done == self.after:
                raise KeyboardInterrupt
            self.done += 1
            yield i, out


def test_a_search_over_a_family_resumes(tmp_path):
    space = '"maps.mu_s_mean" = {gradient = "x", range = [{float = [0.5, 1.0]}, {float = [0.5, 1.0]}]}'
    head = 'trials = 3\nrealisations = 1\nconfirm_realisations = 1\nsampler = "random"'
    path = design_file(tmp_path, head, space)
    spec = load_design(path)
    out = tmp_path / "out"
    with pytest.raises(KeyboardInterrupt):
        run_design(spec, out, executor=DyingExecutor(after=1), batch=2)
    assert "RUNNING" in [t.state.name for t in open_study(spec, out).get_trials()]
    result = run_design(load_design(path), out, executor=SerialExecutor(), batch=2)
    designs = [t.design for t in result.evaluated]
    assert len(designs) == 3 and len(set(designs)) == 3  # no design lost or evaluated twice
    assert len(list((out / "runs").glob("*.nc"))) == 3
    for t in result.evaluated:  # the design recorded is the point's maps, read back from the study
        a, b = t.point["maps.mu_s_mean.range.0"], t.point["maps.mu_s_mean.range.1"]
        assert (
            RunSpec(
                Parameters(**FAST), "smooth", maps=Maps(mu_s_mean={"gradient": "x", "range": [a, b]})
            ).key()
            == t.design
        )
    for t in result.trials:
        if t.state == "interrupted":
            assert result.trials[int(t.reason.rsplit(" ", 1)[1])].point == t.point


def test_maps_enter_the_identity_of_a_search(tmp_path):
    a = load_design(design_file(tmp_path, "", '"maps.mu_s_mean" = {float = [0.3, 1.2]}'))
    b = load_design(design_file(tmp_path, "", '"maps.mu_s_mean" = {float = [0.3, 1.1]}', name="e.toml"))
    c = load_design(
        design_file(
            tmp_path,
            "",
            '"maps.mu_s_mean" = {float = [0.3, 1.2]}',
            "[design.base.maps]\nmu_d_sd = 0.01",
            name="f.toml",
        )
    )
    assert len({a.study_id(), b.study_id(), c.study_id()}) == 3
    with pytest.raises(ConfigError, match="given twice"):
        space_of(
            {
                "maps.mu_s_mean": {"float": [0.3, 1.2]},
                "maps": {"mu_s_mean": {"gradient": "x", "range": [{"float": [0, 1]}, 1]}},
            }
        )
