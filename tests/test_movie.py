"""Movies (springblock.viz.movie, ``springblock movie``): two passes, files that open, frame contents,
fixed colour limits and one-line errors, on tiny runs."""

import imageio.v3 as iio
import numpy as np
import pytest

import springblock as sb
from helpers import one_line_error, springblock
from springblock.cli import main
from springblock.errors import ConfigError, SpringblockError
from springblock.viz import movie

PARAMS = sb.Parameters(nx=10, ny=10, seed=4)
FRAMES = 6
SMALL = (480, 224)  # multiples of 16: rendered faster than the defaults


@pytest.fixture(scope="module")
def result():
    return movie.simulate_for_movie(PARAMS, None, frames=FRAMES)


@pytest.fixture(scope="module")
def saved(result, tmp_path_factory):
    path = tmp_path_factory.mktemp("movie") / "result.nc"
    result.save(path)
    return path


def requested_times(result):
    return sorted(t for label, (t, _) in result.snapshots.items() if label.startswith("t="))


def test_second_pass_repeats_the_first_and_spans_the_rupture(result):
    plain = sb.simulate(PARAMS)  # no snapshots, to the end of the run
    c, c0 = result.coefficients, plain.coefficients
    assert (c.t_peak, c.t_full) == (c0.t_peak, c0.t_full)
    assert c.mu_s == pytest.approx(c0.mu_s, rel=1e-14)  # see movie.check_repeat
    n = len(result.series["mu"])
    for key in ("mu", "ffx", "ffy", "slip", "ever"):  # the same trajectory, bit for bit
        np.testing.assert_array_equal(result.series[key], plain.series[key][:n], err_msg=key)
    times = requested_times(result)
    assert len(times) == FRAMES
    t0, t1 = movie.auto_window(c.t_peak, c.t_full)
    assert times[0] == pytest.approx(t0, abs=PARAMS.time_step) and times[-1] == pytest.approx(
        t1, abs=PARAMS.time_step
    )
    assert t0 < c.t_peak < c.t_full < t1
    assert result.series["time"][-1] <= t1 + PARAMS.sample_interval  # stopped at the last frame


def check_report(report, result, frames, path, n_frames, size):
    assert report.path == path and report.n_frames == n_frames and report.size == size
    assert sorted(p.name for p in path.parent.iterdir() if p.name.startswith(".")) == []  # no temp file
    times = [s.time for s in report.states]
    assert [s.marker_time for s in report.states] == pytest.approx(times, rel=1e-12)
    assert times == pytest.approx(list(frames.times), rel=0)
    for s in report.states:  # the marker sits on the curve at the frame's time
        assert s.marker_mu == pytest.approx(
            float(np.interp(s.time, result.series["time"], result.series["mu"]))
        )
    assert {s.clim for s in report.states} == {(frames.vmin, frames.vmax)}  # fixed over the movie


def test_gif_opens_with_every_frame(result, tmp_path):
    frames = movie.frames_from_result(result, "deformation")
    assert list(frames.times) == pytest.approx(requested_times(result), rel=0)
    path = tmp_path / "rupture.gif"
    report = movie.write_movie(frames, path, fps=5)
    data = iio.imread(path)
    w, h = movie.SIZES[".gif"]
    assert data.shape == (FRAMES, h, w, 3)
    assert not np.array_equal(data[0], data[-1])
    check_report(report, result, frames, path, FRAMES, (w, h))


def test_mp4_opens_with_every_frame(result, tmp_path):
    frames = movie.frames_from_result(result, "stress_x")
    path = tmp_path / "rupture.mp4"
    report = movie.write_movie(frames, path, fps=8, size=SMALL)
    data = iio.imread(path, plugin="FFMPEG")
    assert data.shape == (FRAMES, SMALL[1], SMALL[0], 3)
    check_report(report, result, frames, path, FRAMES, SMALL)


@pytest.mark.parametrize("field", list(movie.FIELDS))
def test_colour_limits_cover_every_frame(result, field):
    f = movie.frames_from_result(result, field)
    values = f.maps[np.isfinite(f.maps)]
    assert f.vmin <= values.min() and values.max() <= f.vmax
    if movie.FIELDS[field].diverging:
        assert f.vmin == -f.vmax > -np.inf  # centred at 0
    if field in ("stress_x", "stress"):  # divided by P: of order mu on a smooth surface
        assert 0.3 < np.abs(values).max() < 3


def test_frame_layout_does_not_move(result):
    f = movie.frames_from_result(result, "deformation")
    r = movie.FrameRenderer(f, SMALL)
    first = r.draw(0)
    boxes = [ax.get_position().bounds for ax in r.fig.axes]
    last = r.draw(FRAMES - 1)
    assert [ax.get_position().bounds for ax in r.fig.axes] == boxes
    assert first.shape == last.shape == (SMALL[1], SMALL[0], 3) and first.dtype == np.uint8


def test_cli_from_result_and_from_config(saved, tmp_path, capsys):
    gif = tmp_path / "slip.gif"
    assert main(["movie", str(saved), "--field", "slipping", "--frames", "3", "--out", str(gif)]) == 0
    assert iio.imread(gif).shape[0] == 3
    assert f"wrote {gif} (3 frames" in capsys.readouterr().out
    mp4 = tmp_path / "out" / "smooth.mp4"
    nc = tmp_path / "again.nc"
    assert (
        main(
            [
                "movie",
                "--set",
                "n=8",
                "--frames",
                "4",
                "--window",
                "0.2 ms:0.25 ms",
                "--fps",
                "4",
                "--save-result",
                str(nc),
                "--out",
                str(mp4),
                "--quiet",
            ]
        )
        == 0
    )
    assert capsys.readouterr().out == ""
    assert iio.imread(mp4, plugin="FFMPEG").shape[0] == 4
    back = sb.Result.load(nc)
    assert requested_times(back) == pytest.approx(
        [2e-4 + k * 5e-5 / 3 for k in range(4)], abs=PARAMS.time_step / 2
    )


@pytest.fixture(scope="module")
def no_snapshots(tmp_path_factory):
    path = tmp_path_factory.mktemp("nosnap") / "plain.nc"
    sb.simulate(sb.Parameters(nx=4, ny=4, duration=2e-5)).save(path)
    return path


@pytest.mark.parametrize(
    "args, message",
    [
        (["--field", "stres"], "--field: unknown field 'stres'"),
        (["--out", "{tmp}/movie.avi"], "unsupported extension '.avi'"),
        (["--out", "{saved}/movie.mp4"], "is a file, not a folder"),
        (["--out", "{tmp}"], "is a directory"),
        (["{nosnap}"], "no field snapshots"),
        (["{tmp}/missing.nc"], "no such file"),
        (["{saved}", "--set", "n=4"], "a saved result is shown as it is"),
        (["{saved}", "--window", "1:2"], "0 snapshot(s) in the window"),
        (["--window", "3e-4:1e-4"], "--window: expected 0 <= T0 < T1"),
        (["--frames", "1"], "--frames: must be an integer in [2,"),
        (["--fps", "-1"], "--fps: must be a number"),
        (["--set", "n=4", "--set", "duration=1e-5"], "cannot choose the movie window automatically"),
    ],
)
def test_errors_exit_2_with_one_line(args, message, tmp_path, saved, no_snapshots, capsys):
    subs = {"tmp": str(tmp_path), "saved": str(saved), "nosnap": str(no_snapshots)}
    args = [a.format(**subs) for a in args]
    if "--out" not in args:
        args += ["--out", str(tmp_path / "m.gif")]
    assert main(["movie", "--no-progress", *args]) == 2
    err = capsys.readouterr().err
    assert message in one_line_error(err)
    assert not (tmp_path / "m.gif").exists()


def test_api_errors_are_config_errors(result, tmp_path):
    with pytest.raises(ConfigError, match="--field"):
        movie.frames_from_result(result, "velocity")
    with pytest.raises(ConfigError, match="video"):
        movie.paper_video("video5", tmp_path, quick=True)
    with pytest.raises(SpringblockError, match="unsupported extension"):
        movie.check_output(tmp_path / "x.webm")
    assert set(movie.PAPER_VIDEOS) == {"video1", "video2", "video3", "video4"}
    assert movie.PAPER_VIDEOS["video2"].surface == "square_cavities:n=10"
    assert {movie.PAPER_VIDEOS[v].field for v in ("video2", "video3", "video4")} == {"stress_x"}
    assert movie.parse_window("auto") is None
    assert movie.parse_window("0.2 ms:250 us") == pytest.approx((2e-4, 2.5e-4))


def test_console_script_error_is_one_line(tmp_path):
    proc = springblock("movie", "--field", "nope", "--out", tmp_path / "m.mp4", timeout=120)
    assert proc.returncode == 2
    assert one_line_error(proc.stderr).startswith("springblock: error: --field: unknown field 'nope'")


@pytest.mark.parametrize("suffix", [".gif", ".mp4"])
def test_failed_render_leaves_no_file(result, tmp_path, monkeypatch, suffix):
    draw = movie.FrameRenderer.draw

    def failing(self, k):
        if k == 2:
            raise KeyboardInterrupt
        return draw(self, k)

    monkeypatch.setattr(movie.FrameRenderer, "draw", failing)
    with pytest.raises(KeyboardInterrupt):
        movie.write_movie(movie.frames_from_result(result), tmp_path / f"m{suffix}", size=SMALL)
    assert list(tmp_path.iterdir()) == []


def test_a_composite_surface_is_filmed_with_its_maps(tmp_path):
    # A configuration with [maps] is run with them: the saved result holds the maps' values and
    # the run's static peak is that of the same run made directly, not that of the uniform one.
    config = tmp_path / "graded.toml"
    config.write_text(
        '[mesh]\nn = 8\n[run]\nseed = 4\n[maps]\nmu_s_mean = {gradient = "x", range = [0.8, 1.2]}\n'
    )
    nc = tmp_path / "graded.nc"
    movie.make_movie(str(config), tmp_path / "graded.gif", frames=3, save_result=nc)
    back = sb.Result.load(nc)
    assert back.maps["mu_s_mean"][:, 0] == pytest.approx(np.linspace(0.8, 1.2, 8))
    assert "with maps of mu_s_mean" in back.attrs["surface_description"]
    params = sb.Parameters(nx=8, ny=8, seed=4)
    mapped = sb.simulate(params, maps=sb.Maps(mu_s_mean={"gradient": "x", "range": [0.8, 1.2]}))
    assert back.coefficients.t_peak == mapped.coefficients.t_peak
    assert back.coefficients.mu_s == mapped.coefficients.mu_s
    assert sb.simulate(params).coefficients.mu_s != mapped.coefficients.mu_s
