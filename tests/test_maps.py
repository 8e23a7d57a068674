"""Maps: parameters that vary from block to block (springblock.model.maps, docs/howto/maps.md).

Checked against what is known without the code under test:

- a uniform map is the scalar parameter: the run is the same to the last bit (each parameter a map
  may give, each form of map), although the kernels of a run with maps read every constant from
  arrays (a second compiled specialisation);
- the effective modulus of a two-material laminate from the kernels' elastic forces: layers across
  the strain (springs in series: the Reuss bound, the strain of each layer inverse to its
  stiffness) and along it (in parallel: the Voigt bound, an affine strain in equilibrium);
- a deterministic threshold map (sd = 0): which blocks detach first and at which step, computed by
  hand from F_mot = K_s V t on the still mesh (every elastic force is exactly zero until then);
- mirror symmetry: a map symmetric under y -> -y, driven at +theta and -theta, gives mirrored
  runs (the same mu(t), F_y of opposite sign);
- invalid maps are one-line ConfigErrors naming the map (exit 2 on the command line), and a
  configuration written back reproduces its maps.
"""

from __future__ import annotations

import numpy as np
import pytest

import springblock as sb
from helpers import STICK_SLIP, assert_identical, cavities, one_line_error
from springblock.engine.kernels import elastic_forces
from springblock.errors import ConfigError
from springblock.model import config as cfg
from springblock.model.maps import Maps
from springblock.studies.tasks import RunSpec

# A stick-slip run of a few thousand steps: event skip, sparse and dense steps, re-sticks with
# redraws, requested snapshots.
BASE = dict(
    nx=8, ny=6, kinetic_duration=1.2e-5, seed=4, snapshot_times=(2e-6,), sample_interval=2e-8, **STICK_SLIP
)


def _run(params, contact=None, maps=None):
    return sb.simulate(params, contact, maps=maps)


def _assert_same_run(a, b):
    assert_identical(a, b)
    assert a.snapshots.keys() == b.snapshots.keys()
    for k in a.snapshots:
        assert a.snapshots[k][0] == b.snapshots[k][0]
        assert a.snapshots[k][1].tobytes() == b.snapshots[k][1].tobytes(), k


# ----- a uniform map is the scalar parameter, bit for bit -------------------------------------


def _uniform_forms(value, nx, ny, tmp_path):
    """The same uniform map written in each form (name -> map)."""
    np.save(tmp_path / "u.npy", np.full((nx, ny), value))
    from PIL import Image

    Image.fromarray(np.full((ny, nx), 77, np.uint8), mode="L").save(tmp_path / "u.png")
    return {
        "constant": value,
        "array": np.full((nx, ny), value),
        "npy": {"file": str(tmp_path / "u.npy")},
        "image": {"file": str(tmp_path / "u.png"), "range": [value, value]},
        "gradient": {"gradient": "x", "range": [value, value]},
        "regions": {"regions": {"contact": value, "free": value}},
        "band": {
            "band": "y",
            "from": 1,
            "to": 3,
            "value": value,
            "else": {"gradient": "y", "range": [value, value]},
        },
        "pattern": {"pattern": "square_pillars:n=2", "value": value, "else": value},
    }


# each parameter a map may give, with a form of map (every form used once at least)
UNIFORM = [
    ("youngs_modulus", "array", "pillars"),
    ("youngs_modulus", "gradient", "smooth"),
    ("density", "regions", "pillars"),
    ("pressure", "npy", "smooth"),
    ("pressure", "pattern", "pillars"),
    ("mu_s_mean", "band", "smooth"),
    ("mu_s_sd", "constant", "smooth"),
    ("mu_d_mean", "image", "pillars"),
    ("mu_d_sd", "gradient", "pillars"),
]


@pytest.mark.parametrize(("name", "form", "surface"), UNIFORM)
def test_a_uniform_map_gives_the_scalar_run_bit_for_bit(name, form, surface, tmp_path):
    p = sb.Parameters(**BASE)
    contact = None if surface == "smooth" else cavities(p.nx, p.ny)
    value = 3.7 if name == "pressure" else float(getattr(p, name))  # any uniform share is 1
    plain = _run(p, contact)
    mapped = _run(p, contact, Maps(**{name: _uniform_forms(value, p.nx, p.ny, tmp_path)[form]}))
    assert mapped.maps.keys() == {name}
    _assert_same_run(plain, mapped)
    assert plain.stats["steps_skipped"] > 0 or surface != "smooth"


def test_every_map_uniform_at_once_is_the_scalar_run_in_both_modes():
    p = sb.Parameters(**BASE)
    maps = Maps(
        **{name: float(getattr(p, name)) for name in ("youngs_modulus", "density", "mu_s_mean", "mu_s_sd")}
    )
    for sparse in (True, False):
        a = sb.Run(p, sparse=sparse).run()
        b = sb.Run(p, maps=maps, sparse=sparse).run()
        _assert_same_run(a, b)


def test_a_run_with_maps_compiles_the_kernels_once_more_not_per_map():
    """Whatever maps a run has, its kernels take one set of types: every material constant an
    array of the same kind (so one compilation serves every run with maps)."""
    from numba.core import types

    from springblock.engine import kernels as K

    advance = K.kernels(False)["advance"]
    p = sb.Parameters(**{**BASE, "kinetic_duration": 1e-6, "max_duration": 2e-6})
    _run(p, maps=Maps(density=1000.0))
    _run(p, maps=Maps(youngs_modulus=8e6, mu_d_sd={"gradient": "x", "range": [0.0, 0.1]}))
    _run(p, cavities(p.nx, p.ny), maps=Maps(pressure=np.ones((p.nx, p.ny)), mu_s_mean=1.1))
    mapped = [sig for sig in advance.signatures if isinstance(sig[2].types[0], types.Array)]
    assert len(mapped) == 1, mapped


# ----- the laminate: springs in series and in parallel ---------------------------------------


def _column_equilibrium(K_block, l, U):
    """The columns' x displacements in equilibrium under a uniaxial strain along x (u_y = 0,
    column 0 held at 0 and the last column at U), found from the kernels' elastic forces alone:
    the net x force of each inner column is linear in the displacements (to the geometric
    nonlinearity), so Newton's method with a finite-difference Jacobian converges in two steps.
    Returns the displacements and the x force on the last column."""
    nx, ny = K_block.shape
    uy = np.zeros((nx, ny))

    def net(a):
        ux = np.concatenate([[0.0], a, [U]])[:, None] * np.ones((1, ny))
        fx, _ = elastic_forces(ux, uy, l, K_block)
        return fx.sum(axis=1), fx

    a = np.linspace(0.0, U, nx)[1:-1]
    d = 1e-3 * U / nx
    for _ in range(3):
        g = net(a)[0][1:-1]
        J = np.empty((nx - 2, nx - 2))
        for c in range(nx - 2):
            e = np.zeros(nx - 2)
            e[c] = d
            J[:, c] = (net(a + e)[0][1:-1] - g) / d
        a = a - np.linalg.solve(J, g)
    sums, fx = net(a)
    return a, sums, fx


def test_laminate_across_the_strain_is_springs_in_series():
    """Layers normal to x (material A on the first n_A columns, B after), stretched along x with
    u_y = 0: the equilibrium found from the kernels' forces carries the same force through every
    column pair, so the compliances add (springs in series): the Reuss bound,
    1/C = f_A / C_A + f_B / C_B, with C_A, C_B those of the homogeneous meshes (through the same
    kernels) and the interface at mid-bond (each spring is half in each block): f_A =
    (n_A - 1/2) / (nx - 1)."""
    p = sb.Parameters(nx=10, ny=5)
    l, nx, ny, nA = p.spacing, p.nx, p.ny, 4
    kA, kB = 37.5, 7.5  # [N/m]: E = 10 MPa and 2 MPa with the paper's K_int = 3/8 E l_z
    U = 1e-6 * (nx - 1) * l  # a mean strain of 1e-6
    K_block = np.where(np.arange(nx)[:, None] < nA, kA, kB) * np.ones((nx, ny))
    a, sums, fx = _column_equilibrium(K_block, l, U)
    F = -sums[-1]
    assert np.max(np.abs(sums[1:-1])) < 1e-9 * F and sums[0] == pytest.approx(F, rel=1e-9)
    assert np.max(np.abs(fx[1:-1])) < 1e-5 * F  # block by block, not only per column
    # the strain of a layer is inverse to its stiffness: A's pairs stretch kB / kA times B's
    du = np.diff(np.concatenate([[0.0], a, [U]]))
    assert du[0] / du[-1] == pytest.approx(kB / kA, rel=1e-5)

    def C(K_hom):  # the stiffness per column pair of a homogeneous mesh, F (nx - 1) / U
        return -_column_equilibrium(K_hom, l, U)[1][-1] * (nx - 1) / U

    C_A, C_B = C(np.full((nx, ny), kA)), C(np.full((nx, ny), kB))
    fA = (nA - 0.5) / (nx - 1)
    assert F * (nx - 1) / U == pytest.approx(1.0 / (fA / C_A + (1 - fA) / C_B), rel=1e-5)
    # and the homogeneous mesh has the uniaxial-strain stiffness of the stencil, C11 l = 3/2 K_int
    assert C_A == pytest.approx(kA * (ny + (ny - 1) / 2), rel=1e-5)


def test_laminate_along_the_strain_is_springs_in_parallel():
    """Layers normal to y (material A on the first n_A rows, B above), stretched along x under
    uniaxial stress: both materials have Poisson ratio 1/3, so the affine field u_x = eps x,
    u_y = -eps y / 3 is in equilibrium at every block (no force but on the loaded ends), and the
    forces of the layers add (springs in parallel, the Voigt bound): the force of the laminate is
    that of a homogeneous mesh of the n_A rows of A, plus that of the rows of B, plus the two
    diagonal springs of each column pair across the interface (k_AB / 2 each, pulling with
    k_AB eps l / 6 along x)."""
    l, nx, ny, nA = 1e-5, 6, 9, 5
    kA, kB = 37.5, 7.5
    eps = 1e-6

    def force(K_block):
        n, m = K_block.shape
        x = np.arange(n)[:, None] * l * np.ones((1, m))
        y = np.arange(m)[None, :] * l * np.ones((n, 1))
        fx, fy = elastic_forces(eps * x, -eps * y / 3, l, K_block)
        F = -fx[-1].sum()
        assert np.max(np.abs(fx[1:-1])) < 1e-5 * F / m and np.max(np.abs(fy[1:-1])) < 1e-5 * F / m
        assert fx[0].sum() == pytest.approx(F, rel=1e-9)
        return F

    K_block = np.where(np.arange(ny)[None, :] < nA, kA, kB) * np.ones((nx, ny))
    F = force(K_block)
    k_AB = 2 * kA * kB / (kA + kB)
    F_parts = force(np.full((nx, nA), kA)) + force(np.full((nx, ny - nA), kB)) + k_AB * eps * l / 3
    assert F == pytest.approx(F_parts, rel=1e-5)
    # as moduli: the Voigt mean of the homogeneous meshes' forces per row
    assert F / (eps * l) == pytest.approx(
        kA * (nA + (nA - 1) / 3) + kB * (ny - nA + (ny - nA - 1) / 3) + k_AB / 3, rel=1e-5
    )


def test_bond_stiffness_is_series_and_exact_for_equal_blocks():
    from springblock.engine.kernels import bond_stiffness

    k = np.array([[2.0, 2.0], [6.0, 2.0]])
    kE, kN, kD, kA = bond_stiffness(k)
    assert kE[1, 0] == 2 * 2 * 6 / 8 and kE[1, 1] == 2.0
    assert kN[0, 1] == 2.0 and kN[1, 1] == 2 * 6 * 2 / 8
    assert kD[1, 1] == 0.5 * 2.0  # (0, 0) -> (1, 1): both 2
    assert kA[1, 1] == 0.5 * 2 * 2 * 6 / 8  # (0, 1) -> (1, 0)
    odd = 0.1 + 0.2  # a value whose 2 k k / (2 k) is not k to the bit
    assert bond_stiffness(np.full((2, 2), odd))[0][1, 0] == odd


# ----- deterministic thresholds: the first detachment by hand ------------------------------------


def _first_step(thr, Ks, V, h):
    """The first step n at which (K_s (V n h))^2 > thr^2, with the kernels' arithmetic."""
    n = int(thr / (Ks * V * h)) - 2
    while (0.0 + Ks * (V * (n * h))) ** 2 <= thr * thr:
        n += 1
    return n


@pytest.mark.parametrize("with_pressure", [False, True])
def test_a_graded_threshold_map_detaches_its_weakest_column_first_at_the_computed_step(with_pressure):
    """sd = 0 and mu_s graded along x: until the first detachment every block is still, every
    elastic force is exactly zero, and F_mot = K_s V t on each block; the column with the smallest
    mu_s F_n detaches first, at the first step with K_s V t > mu_s F_n. With a pressure map the
    load share decides too: the lightest-loaded column goes first although its mu_s is not the
    smallest."""
    p = sb.Parameters(nx=6, ny=3, mu_s_sd=0.0, mu_d_sd=0.0, sample_interval=1e-8, kinetic_duration=2e-6)
    mu = np.linspace(0.8, 1.3, p.nx)
    maps = {"mu_s_mean": {"gradient": "x", "range": [0.8, 1.3]}}
    share = np.ones(p.nx)
    if with_pressure:
        share = np.array([2.0, 1.0, 0.5, 1.0, 1.0, 1.0])  # column 2: mu 1.0 but half the load
        maps["pressure"] = np.repeat(share[:, None], p.ny, axis=1)
    run = sb.Run(p, maps=Maps(**maps))
    res = run.run()
    F_n = p.F_N / p.n_blocks * share / share.mean()
    weakest = int(np.argmin(mu * F_n))
    assert weakest == (2 if with_pressure else 0)
    n1 = _first_step(
        float(run.material.mu_s_mean[weakest, 0] * run.fn[weakest, 0]), p.K_s, p.slider_velocity, p.time_step
    )
    assert n1 == pytest.approx(mu[weakest] * F_n[weakest] / (p.K_s * p.slider_velocity * p.time_step), abs=2)
    ever = res.series["ever"]
    first = int(np.argmax(ever > 0))
    assert first == n1  # every step sampled
    assert ever[first] == pytest.approx(p.ny / p.n_blocks)  # the whole column, nothing else
    # up to then mu(t) = sum K_s V t / F_N, the shear springs alone
    t = (n1 - 1) * p.time_step
    assert res.series["mu"][n1 - 1] == pytest.approx(
        p.n_blocks * p.K_s * p.slider_velocity * t / p.F_N, rel=1e-12
    )


def test_a_stiffer_column_detaches_first_with_a_modulus_map():
    """The same with a Young's modulus map: K_s grows with E, so under the same threshold the
    stiffest column's shear spring reaches it first, at the step computed from its own K_s."""
    p = sb.Parameters(nx=5, ny=3, mu_s_sd=0.0, mu_d_sd=0.0, sample_interval=1e-8, kinetic_duration=2e-6)
    E = np.array([10e6, 10e6, 14e6, 10e6, 10e6])
    run = sb.Run(p, maps=Maps(youngs_modulus=np.repeat(E[:, None], p.ny, axis=1)))
    res = run.run()
    Ks = 3 / 8 * E[2] * p.spacing**2 / p.lz
    n1 = _first_step(p.mu_s_mean * p.F_n(p.n_blocks), Ks, p.slider_velocity, p.time_step)
    first = int(np.argmax(res.series["ever"] > 0))
    assert first == n1
    assert res.series["ever"][first] == pytest.approx(p.ny / p.n_blocks)


# ----- mirror symmetry -------------------------------------------------------------------------


def test_a_mirror_symmetric_map_driven_at_plus_and_minus_theta_gives_mirrored_runs():
    """Maps symmetric under j -> ny - 1 - j (a soft band in the middle rows, thresholds graded
    along x, sd = 0: no randomness) and a drive at +theta and -theta: the runs are mirror images,
    so mu(t) and F_x agree and F_y changes sign, to rounding. The mirrored run sums its forces in
    another order, so the two differ in the last bits; a regime of steady sliding (strong damping,
    a fast slider) keeps that difference at rounding, where stick-slip, chaotic, would amplify it
    (to 1e-5 in (mu_d)_M over 1000 steps at v = 1 cm/s and the default damping)."""
    p = sb.Parameters(
        nx=8, ny=7, mu_s_sd=0.0, mu_d_sd=0.0, slider_velocity=0.05, damping=5e6, kinetic_duration=1e-5
    )
    maps = Maps(
        youngs_modulus={"band": "y", "from": 2, "to": 5, "value": "4 MPa", "else": "10 MPa"},
        mu_s_mean={"gradient": "x", "range": [0.9, 1.2]},
        mu_d_mean={"regions": {"contact": 0.4, "free": 0.0}},
    )
    contact = np.ones((p.nx, p.ny), bool)
    contact[3:5, 0] = contact[3:5, -1] = False  # a symmetric pattern too
    up = sb.simulate(p.replace(sliding_angle=30.0), contact, maps=maps)
    down = sb.simulate(p.replace(sliding_angle=-30.0), contact, maps=maps)
    assert up.stats["full_detachment_step"] == down.stats["full_detachment_step"] > 0
    assert up.mu_s == pytest.approx(down.mu_s, rel=1e-12, abs=0)
    assert up.mu_d == pytest.approx(down.mu_d, rel=1e-12, abs=0)
    scale = np.max(np.abs(up.series["ffx"]))
    np.testing.assert_allclose(up.series["ffx"], down.series["ffx"], rtol=0, atol=1e-10 * scale)
    np.testing.assert_allclose(up.series["ffy"], -down.series["ffy"], rtol=0, atol=1e-10 * scale)
    np.testing.assert_allclose(
        up.final_state.ux, down.final_state.ux[:, ::-1], rtol=0, atol=1e-10 * p.spacing
    )
    np.testing.assert_allclose(
        up.final_state.uy, -down.final_state.uy[:, ::-1], rtol=0, atol=1e-10 * p.spacing
    )


# ----- invalid maps ------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("maps", "key", "words"),
    [
        ({"youngs_modulus": np.ones((3, 3))}, "maps.youngs_modulus", "shape (3, 3)"),
        ({"density": np.full((6, 5), np.nan)}, "maps.density", "finite"),
        ({"youngs_modulus": "-5 MPa"}, "maps.youngs_modulus", "> 0 Pa"),
        ({"mu_s_sd": {"gradient": "x", "range": [-0.1, 0.1]}}, "maps.mu_s_sd", ">= 0"),
        ({"mu_d_mean": {"regions": {"contact": -0.5, "free": 0.0}}}, "maps.mu_d_mean", ">= 0"),
        (
            {"mu_s_mean": {"band": "x", "from": 0, "to": 2, "value": 0.0, "else": 1.0}},
            "maps.mu_s_mean",
            "> 0 on every contact block",
        ),
        ({"pressure": 0.0}, "maps.pressure", "at least one must carry load"),
        ({"youngs_modulus": "5 m/s"}, "maps.youngs_modulus", "dimension"),
        ({"stiffness": 3.0}, "maps.stiffness", "no map of this name"),
        ({"density": {"gradient": "z", "range": [1, 2]}}, "maps.density.gradient", "'x'"),
        ({"density": {"file": "nowhere.png", "range": [1, 2]}}, "maps.density.file", "not found"),
        ({"density": {"file": "nowhere.png"}}, "maps.density.range", "range"),
        ({"density": {"regions": {"contact": 1.0}}}, "maps.density.regions", "both"),
        ({"density": "1e-3 kg/m^3"}, "maps.density", "stability"),
        (
            {"youngs_modulus": {"gradient": "x", "range": ["10 MPa", "1e12 Pa"]}},
            "maps.youngs_modulus",
            "stability",
        ),
    ],
)
def test_an_invalid_map_is_a_config_error_naming_it(maps, key, words):
    p = sb.Parameters(nx=6, ny=5, duration=1e-7)
    with pytest.raises(ConfigError) as err:
        sb.Run(p, maps=Maps(**maps) if "stiffness" not in maps else maps)
    assert err.value.key == key, err.value
    assert words in str(err.value) and "\n" not in str(err.value)


def test_a_density_map_with_relative_damping_is_refused():
    p = sb.Parameters(nx=4, ny=4, damping_mode="relative", duration=1e-7)
    with pytest.raises(ConfigError, match="maps.density: needs damping_mode"):
        sb.Run(p, maps=Maps(density=1000.0))


def test_the_command_line_refuses_a_bad_map_in_one_line(tmp_path, capsys):
    from springblock.cli import main

    assert (
        main(["run", "--set", "n=4", "--set", "maps.youngs_modulus='-3 MPa'", "--out", str(tmp_path / "r")])
        == 2
    )
    line = one_line_error(capsys.readouterr().err)
    assert "maps.youngs_modulus" in line and not (tmp_path / "r").exists()
    assert (
        main(
            [
                "surface",
                "show",
                "smooth",
                "--n",
                "4",
                "--map",
                "density=[[1, 2]]",
                "--out",
                str(tmp_path / "s.png"),
            ]
        )
        == 2
    )
    assert "maps.density" in one_line_error(capsys.readouterr().err)


# ----- configurations, results, keys -----------------------------------------------------------

CONFIG_MAPS = {
    "youngs_modulus": {"regions": {"contact": "20 MPa", "free": "5 MPa"}},
    "density": {
        "band": "y",
        "from": 1,
        "to": 3,
        "value": "1 g/cm^3",
        "else": {"gradient": "x", "range": [1200, 1500]},
    },
    "mu_s_mean": {"pattern": "transversal_grooves:n=2", "value": 1.1, "else": 0.9},
    "pressure": {"file": "p.npy"},
}


def test_a_written_configuration_reproduces_its_maps(tmp_path):
    np.save(tmp_path / "p.npy", np.linspace(1, 2, 36).reshape(6, 6))
    config = {"mesh": {"n": 6}, "surface": {"pattern": "square_pillars", "n": 2}, "maps": CONFIG_MAPS}
    rc = cfg.resolve(config, base_dir=tmp_path)
    text = rc.to_toml()
    assert "[maps]" in text
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "config.toml").write_text(text)
    again = cfg.load(tmp_path / "sub" / "config.toml")
    assert again.maps == rc.maps
    a = rc.maps.resolve(6, 6, rc.contact())
    b = again.maps.resolve(6, 6, again.contact())
    assert a.keys() == b.keys() == set(CONFIG_MAPS)
    for k in a:
        assert a[k].tobytes() == b[k].tobytes()
    assert a["youngs_modulus"][0, 0] == 20e6 and a["youngs_modulus"][2, 0] == 5e6
    assert a["density"][4, 2] == 1000.0 and a["density"][5, 0] == 1500.0


def test_a_run_folder_records_the_maps(tmp_path):
    from springblock.rundir import run_in_directory

    np.save(tmp_path / "p.npy", np.linspace(1, 2, 36).reshape(6, 6))
    config = tmp_path / "c.toml"
    config.write_text(
        '[mesh]\nn = 6\n[run]\nkinetic_duration = "2e-5 s"\n[maps]\npressure = {file = "p.npy"}\n'
        'youngs_modulus = {gradient = "x", range = ["8 MPa", "12 MPa"]}\n'
    )
    done = run_in_directory(config, tmp_path / "r")
    again = cfg.load(tmp_path / "r" / "config.toml")
    assert again.maps == cfg.load(config).maps
    saved = sb.Result.load(tmp_path / "r" / "result.nc")
    assert saved.maps.keys() == {"pressure", "youngs_modulus"}
    assert np.array_equal(saved.maps["pressure"], np.linspace(1, 2, 36).reshape(6, 6))
    assert saved.maps["youngs_modulus"][-1, 0] == 12e6 and "file_sha256" in saved.attrs["maps"]
    assert saved.mu_s == done.result.mu_s


def test_an_array_map_is_not_written_to_a_configuration(tmp_path):
    from springblock.rundir import run_in_directory

    rc = cfg.RunConfig(sb.Parameters(nx=4, ny=4), maps=Maps(density=np.full((4, 4), 1000.0)))
    with pytest.raises(ConfigError, match="maps.density: an array cannot be written"):
        rc.to_toml()
    with pytest.raises(ConfigError, match="maps.density: an array cannot be written"):
        run_in_directory(rc, tmp_path / "r")  # refused before the run, not after it
    assert not (tmp_path / "r").exists()


def test_maps_enter_the_run_key_and_runs_without_maps_keep_theirs(tmp_path):
    p = sb.Parameters(nx=6, ny=6)
    plain = RunSpec(p, "smooth")
    assert "maps" not in plain.resolved()
    assert plain.key() == RunSpec(p, "smooth", maps=Maps()).key()
    a = RunSpec(p, "smooth", maps=Maps(youngs_modulus="10 MPa"))
    assert a.key() != plain.key() and a.key() == RunSpec(p, "smooth", maps=Maps(youngs_modulus=1e7)).key()
    f = tmp_path / "e.npy"
    np.save(f, np.full((6, 6), 1e7))
    b = RunSpec(p, "smooth", maps=Maps(youngs_modulus={"file": str(f)}))
    key = b.key()
    np.save(f, np.full((6, 6), 2e7))
    assert RunSpec(p, "smooth", maps=Maps(youngs_modulus={"file": str(f)})).key() != key
    assert b.with_seed(3).maps == b.maps


def test_a_checkpointed_run_with_maps_resumes_bit_for_bit(tmp_path):
    p = sb.Parameters(**BASE)
    maps = Maps(
        youngs_modulus={"gradient": "y", "range": ["8 MPa", "12 MPa"]},
        pressure={"gradient": "x", "range": [1, 2]},
    )
    whole = sb.Run(p, maps=maps).run()
    run = sb.Run(p, maps=maps)
    run.advance(700)
    run.save_checkpoint(tmp_path / "c.npz")
    resumed = sb.Run.from_checkpoint(tmp_path / "c.npz")
    assert resumed.maps.given().keys() == {"youngs_modulus", "pressure"}
    _assert_same_run(whole, resumed.run())


def test_surface_show_draws_one_panel_per_map(tmp_path, capsys):
    from springblock.cli import main

    config = tmp_path / "c.toml"
    config.write_text(
        '[mesh]\nn = 8\n[surface]\npattern = "square_pillars"\nn = 2\n[maps]\n'
        'youngs_modulus = {regions = {contact = "20 MPa", free = "5 MPa"}}\n'
    )
    out = tmp_path / "s.png"
    assert (
        main(
            [
                "surface",
                "show",
                str(config),
                "--map",
                "mu_s_mean={gradient='x', range=[0.8, 1.2]}",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    text = capsys.readouterr().out
    assert "map youngs_modulus: contact: 2e+07 Pa; free: 5e+06 Pa; 5e+06 .. 2e+07 Pa" in text
    assert "map mu_s_mean: gradient along x, 0.8 .. 1.2; 0.8 .. 1.2" in text
    from PIL import Image

    with Image.open(out) as img:
        assert img.size[0] > 2.5 * img.size[1]  # three panels side by side


def test_the_load_share_keeps_the_total_normal_load():
    p = sb.Parameters(nx=6, ny=4)
    contact = cavities(6, 4)
    run = sb.Run(p, contact, maps=Maps(pressure={"gradient": "x", "range": [1.0, 5.0]}))
    assert run.fn.sum() == pytest.approx(p.F_N, rel=1e-14)
    assert np.all(run.fn[~contact] == 0) and run.fn[5, 0] / run.fn[0, 0] == pytest.approx(5.0)


def test_a_file_enters_the_run_key_by_its_content_not_its_path(tmp_path):
    # a study resumed in another folder (or a moved project) finds its runs again
    p = sb.Parameters(nx=6, ny=6)
    mask = np.zeros((6, 6), bool)
    mask[::2] = True
    for d in ("a", "b"):
        (tmp_path / d).mkdir()
        np.save(tmp_path / d / "m.npy", mask)
        np.save(tmp_path / d / "e.npy", np.full((6, 6), 1e7))

    def spec(d):
        f = tmp_path / d
        return RunSpec(
            p,
            {"pattern": "mask", "file": str(f / "m.npy")},
            maps=Maps(youngs_modulus={"file": str(f / "e.npy")}),
        )

    assert spec("a").key() == spec("b").key()
    assert spec("a").surface["file"] != spec("b").surface["file"]  # the spec still names its own file
    np.save(tmp_path / "b" / "m.npy", ~mask)
    assert spec("a").key() != spec("b").key()
    levels = {
        "pattern": "square_pillars",
        "n": 2,
        "levels": [{"pattern": "mask", "file": str(tmp_path / "a" / "m.npy")}],
    }
    moved = {**levels, "levels": [{"pattern": "mask", "file": str(tmp_path / "c.npy")}]}
    np.save(tmp_path / "c.npy", mask)
    assert RunSpec(p, levels).key() == RunSpec(p, moved).key()
