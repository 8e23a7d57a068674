"""The pull of moving neighbours on stuck blocks under relative damping (``neighbour_pull``):
its size by hand on a 3 x 3 mesh, that it changes nothing while every block is stuck, that it is
off by default, and that it is refused where it does not apply."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import springblock as sb
from springblock.engine.run import Run
from springblock.engine.state import init_state
from springblock.errors import ConfigError
from springblock.studies.tasks import RunSpec

# Thresholds without spread: every block has mu_s = 1 and mu_d = 0.5 (and keeps them).
BASE = dict(nx=3, ny=3, damping_mode="relative", mu_s_sd=0.0, mu_d_sd=0.0, duration=1e-7, seed=3)


def centre_step(pull_over_threshold: float, neighbour_pull: bool):
    """One step from rest at t = 0 (no elastic force, no shear-spring force: F_mot = 0 on every
    block), with the 8 neighbours of the centre slipping at velocity (v, 0) and the centre stuck.
    v is chosen so that the centre's pull, gamma m sum_j v_j = 8 gamma m v, is the given
    multiple of its threshold mu_s F_n. Returns the run after the step and the numbers."""
    params = sb.Parameters(**BASE, neighbour_pull=neighbour_pull)
    m = params.density * params.spacing**2 * params.spacing  # l_z = l
    gamma_m = params.damping * m
    fn = params.F_N / 9
    v = pull_over_threshold * 1.0 * fn / (8 * gamma_m)
    state = init_state(params)
    state.vx[:, :] = v
    state.vx[1, 1] = 0.0
    state.slipping[:, :] = 1
    state.slipping[1, 1] = 0
    state.ever[:, :] = state.slipping
    run = Run(params, state=state)
    run.advance(1)
    return run, dict(v=v, fn=fn, pull=8 * gamma_m * v, F_N=params.F_N)


@pytest.mark.parametrize("pull_over_threshold", [0.5, 2.0])
def test_the_pull_is_eight_gamma_m_v_by_hand(pull_over_threshold):
    # Without the pull the centre feels nothing (F_mot = 0) and stays stuck; with it, it detaches
    # exactly when 8 gamma m v exceeds mu_s F_n. While stuck, its static friction holds the pull,
    # -8 gamma m v along x, beside the kinetic friction -mu_d F_n of each sliding neighbour.
    off, n = centre_step(pull_over_threshold, False)
    on, _ = centre_step(pull_over_threshold, True)
    assert off.state.slipping[1, 1] == 0
    assert on.state.slipping[1, 1] == (1 if pull_over_threshold > 1 else 0)
    kinetic = 8 * 0.5 * n["fn"]
    assert off.rec["ffx"][0] == pytest.approx(-kinetic, rel=1e-12)
    if pull_over_threshold < 1:
        assert on.rec["ffx"][0] == pytest.approx(-kinetic - n["pull"], rel=1e-12)
    else:  # detached at this step start, at rest: kinetic friction against the total force (+x)
        assert on.rec["ffx"][0] == pytest.approx(-kinetic - 0.5 * n["fn"], rel=1e-12)
    assert off.rec["ffy"][0] == pytest.approx(0.0, abs=1e-12 * kinetic)


def test_nothing_changes_while_every_block_is_stuck():
    # Before the first detachment every velocity is 0, so the pull is 0: the same static rise,
    # bit for bit, up to the first slip; and runs with the pull differ only afterwards.
    p = sb.Parameters(nx=8, ny=8, damping_mode="relative", seed=5, kinetic_duration=1e-4)
    p = p.replace(damping=0.3 * p.omega)  # gamma/omega = 0.3: collective slips
    off = sb.simulate(p)
    on = sb.simulate(p.replace(neighbour_pull=True))
    first = int(np.flatnonzero(off.series["slip"] > 0)[0])
    assert first > 10
    np.testing.assert_array_equal(off.series["mu"][:first], on.series["mu"][:first])
    assert not np.array_equal(off.series["mu"], on.series["mu"])


def test_off_by_default_and_old_run_keys_kept():
    p = sb.Parameters(nx=4, ny=4, damping_mode="relative")
    assert p.neighbour_pull is False
    assert "neighbour_pull" not in RunSpec(p, "smooth").resolved()["params"]
    assert RunSpec(p.replace(neighbour_pull=True), "smooth").key() != RunSpec(p, "smooth").key()


@pytest.mark.parametrize(
    "kw, words",
    [
        (dict(neighbour_pull=True), "relative damping only"),
        (dict(neighbour_pull=True, damping_mode="relative", quiet_step=2), "quiet stepping"),
    ],
)
def test_refused_where_it_does_not_apply(kw, words):
    with pytest.raises(ConfigError, match=words) as info:
        sb.Parameters(nx=4, ny=4, **kw)
    assert info.value.key == "neighbour_pull"


def test_written_and_read_back_in_a_configuration(tmp_path):
    from springblock.model import config as cfg

    rc = cfg.resolve({"mesh": {"n": 4}, "damping": {"damping_mode": "relative", "neighbour_pull": True}})
    assert rc.params.neighbour_pull is True
    path = tmp_path / "c.toml"
    path.write_text(rc.to_toml())
    assert cfg.load(path).params == rc.params
    assert dataclasses.replace(rc.params, neighbour_pull=False) != rc.params
