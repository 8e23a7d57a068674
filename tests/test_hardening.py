"""The classes of failure of docs/reliability.md ("What no command does"), classes 2, 4 and 5: results
lost to the terminal, silent changes of what the user asked for, the environment. Each class is
tested as a class (property-based where it is a range of values), not only by its examples; the
refusals of class 4 are also entries of the bad-input table (tests/test_bad_input.py)."""

from __future__ import annotations

import errno
import io
import os
import signal
import subprocess
import sys
import time
import tomllib
import warnings
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from helpers import TINY_SWEEP_BASE, one_line_error, png_header, springblock, summary_rows
from springblock.cli import main
from springblock.cli.common import command_line
from springblock.cli.streams import GuardedStream, shown
from springblock.errors import ConfigError
from springblock.model import config as cfg
from springblock.model.params import Parameters, parameter_warnings
from springblock.model.schema import read_int
from springblock.observe.result import Result
from springblock.rundir import OUTPUTS, run_in_directory
from springblock.studies.tasks import compile_kernels

TINY = ["--set", "n=6", "--set", 'kinetic_duration="2e-5 s"', "--no-progress"]
FAST = settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])


def files_of(folder: Path) -> dict[str, tuple[bytes, int]]:
    return {p.name: (p.read_bytes(), p.stat().st_mtime_ns) for p in sorted(folder.iterdir())}


# ----- 2. results lost to the terminal --------------------------------------------------------


class FailingStream(io.StringIO):
    """A stdout that fails with ``code`` after ``ok`` successful writes (a pipe closed by its
    reader: EPIPE; a full device: ENOSPC)."""

    def __init__(self, code: int, ok: int):
        super().__init__()
        self.code, self.ok = code, ok

    def write(self, text):
        if self.ok <= 0:
            raise OSError(self.code, os.strerror(self.code))
        self.ok -= 1
        return super().write(text)


@FAST
@given(code=st.sampled_from([errno.EPIPE, errno.ENOSPC, errno.EIO]), ok=st.integers(0, 8))
def test_a_failing_stdout_costs_no_file_and_prints_no_traceback(
    code, ok, tmp_path_factory, monkeypatch, capsys
):
    out = tmp_path_factory.mktemp("stdout") / "run"
    stream = FailingStream(code, ok)
    monkeypatch.setattr(sys, "stdout", stream)
    rc = main(["run", *TINY, "--out", str(out)])
    err = capsys.readouterr().err
    assert sorted(p.name for p in out.iterdir()) == sorted(OUTPUTS)  # every file, whenever it failed
    complete = stream.getvalue().endswith("(result.nc, friction.png, config.toml, summary.txt)\n")
    if code == errno.EPIPE or complete:  # the reader's choice, or everything was printed
        assert rc == 0 and err == ""
    else:
        assert rc == 2
        assert "cannot write to standard output" in one_line_error(err)


@pytest.mark.parametrize("code", [errno.EPIPE, errno.ENOSPC])
def test_a_sweep_and_its_listings_survive_a_failing_stdout(code, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "s.toml").write_text(TINY_SWEEP_BASE + "\n[grid]\n'load.pressure' = [5e4, 6e4]\n")
    for args in (
        ["sweep", "s.toml", "--out", "st", "--dry-run"],
        ["sweep", "s.toml", "--out", "st", "--workers", "1"],
        ["sweep", "status", "st"],
    ):
        monkeypatch.setattr(sys, "stdout", FailingStream(code, 1))
        rc = main(args)
        err = capsys.readouterr().err
        if code == errno.EPIPE:
            assert rc == 0 and err == "", (args, err)
        else:
            assert rc == 2 and "cannot write to standard output" in one_line_error(err)
    assert [r["status"] for r in summary_rows(tmp_path / "st")] == ["done", "done"]


def test_a_guarded_stream_never_raises_and_shows_stray_bytes():
    class Broken(io.StringIO):
        def flush(self):
            raise BrokenPipeError(errno.EPIPE, "Broken pipe")

    inner = Broken()
    guard = GuardedStream(inner)
    assert guard.write("a \udcff b\n") == len("a \udcff b\n")
    assert inner.getvalue() == "a \\xff b\n"  # printable in any encoding
    guard.flush()  # fails underneath, recorded
    assert guard.error is not None and guard.error.errno == errno.EPIPE
    guard.write("more")  # dropped
    assert inner.getvalue() == "a \\xff b\n"


@given(st.text())
def test_shown_text_is_always_writable_as_utf8(text):
    text = shown(text)
    assert text.encode("utf-8").decode("utf-8") == text  # never raises, whatever the surrogates
    assert shown(text) == text


def test_run_piped_into_head_keeps_every_file(tmp_path):
    out = tmp_path / "run"
    proc = subprocess.Popen(
        [sys.executable, "-m", "springblock", "run", *TINY, "--out", str(out)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    proc.stdout.readline()
    proc.stdout.close()  # `| head -1`
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=300) == 0
    assert "Traceback" not in err and "error" not in err, err
    assert sorted(p.name for p in out.iterdir()) == sorted(OUTPUTS)


def test_closed_standard_descriptors_cost_nothing(tmp_path):
    """``springblock run ... >&- 2>&-``: Python has no stdout or stderr; the run is made, with a
    warning that has nowhere to go, and no file it writes takes the number of a closed one."""

    def close_stdout_and_stderr():
        os.close(1)
        os.close(2)

    proc = subprocess.run(
        [sys.executable, "-m", "springblock", "run", *TINY, "--set", "mu_d_mean=2", "--out", "r"],
        cwd=tmp_path,
        preexec_fn=close_stdout_and_stderr,
        timeout=300,
    )
    assert proc.returncode == 0
    assert sorted(p.name for p in (tmp_path / "r").iterdir()) == sorted(OUTPUTS)
    assert Result.load(tmp_path / "r" / "result.nc").params.mu_d_mean == 2


def test_sweep_to_a_full_device_is_one_line_and_keeps_the_store(tmp_path):
    (tmp_path / "s.toml").write_text(TINY_SWEEP_BASE + "\n[grid]\n'load.pressure' = [5e4, 6e4]\n")
    with open("/dev/full", "w") as full:
        proc = subprocess.run(
            [sys.executable, "-m", "springblock", "sweep", "s.toml", "--out", "st", "--workers", "1"],
            cwd=tmp_path,
            stdout=full,
            stderr=subprocess.PIPE,
            text=True,
            timeout=300,
        )
    assert proc.returncode == 2
    assert "cannot write to standard output (No space left on device)" in one_line_error(proc.stderr)
    assert [r["status"] for r in summary_rows(tmp_path / "st")] == ["done", "done"]


# ----- 4. silent changes of what the user asked for --------------------------------------------


@given(st.integers())
def test_integers_are_read_exactly(n):
    assert read_int("n", n) == n and type(read_int("n", n)) is int


@given(st.integers(-(2**53) + 1, 2**53 - 1))
def test_floats_below_2_53_that_hold_an_integer_are_that_integer(n):
    assert read_int("n", float(n)) == n


@given(
    st.floats(min_value=2.0**53, allow_infinity=False) | st.floats(max_value=-(2.0**53), allow_infinity=False)
)
def test_floats_from_2_53_on_are_refused(x):
    with pytest.raises(ConfigError, match="2\\^53 or more"):
        read_int("seed", x)


@given(st.one_of(st.integers().map(str), st.text(), st.floats().map(repr), st.booleans(), st.none()))
def test_strings_and_non_numbers_are_no_integers(value):
    with pytest.raises(ConfigError) as err:
        read_int("n", value)
    assert len(str(err.value)) < 200  # a long value is cut in the message


@given(st.integers(0, 2**63 - 1))
def test_every_seed_runs_as_written(seed):
    assert cfg.load(None, ["n=6"], seed).params.seed == seed
    assert cfg.load(None, ["n=6", f"seed={seed}"]).params.seed == seed


@pytest.mark.parametrize("digits", [400, 4301, 5000])
def test_huge_integers_in_a_file_or_override_are_one_error(digits, tmp_path):
    (tmp_path / "c.toml").write_text(f"[run]\nseed = {'9' * digits}\n")
    for call in (lambda: cfg.load(tmp_path / "c.toml"), lambda: cfg.load(None, [f"seed={'9' * digits}"])):
        with pytest.raises(ConfigError) as err:
            call()
        assert len(str(err.value)) < 300


_steps = st.integers(1, 400)


@given(n_run=_steps, n_sample=_steps, n_snap=st.integers(0, 500))
def test_the_times_of_a_fixed_duration_run_fall_within_it(n_run, n_sample, n_snap):
    h = 1e-8
    kwargs = dict(nx=4, ny=4, duration=n_run * h, sample_interval=n_sample * h, snapshot_times=(n_snap * h,))
    if n_snap <= n_run:
        p = Parameters(**kwargs)
        assert p.steps_per_sample == n_sample
        # whole numbers of steps: a warning only for a series that would hold one sample
        one_sample = 1 < n_sample >= n_run
        assert [w.split(":")[0] for w in parameter_warnings(p)] == (["sample_interval"] if one_sample else [])
    else:
        with pytest.raises(ConfigError) as err:
            Parameters(**kwargs)
        assert err.value.key == "snapshot_times"


@given(fraction=st.floats(1e-6, 0.999))
def test_a_duration_shorter_than_one_step_is_refused(fraction):
    with pytest.raises(ConfigError, match="shorter than one time step"):
        Parameters(nx=4, ny=4, duration=fraction * 1e-8, sample_interval=1e-8)


@given(steps=st.floats(1.0, 300.0))
def test_a_duration_that_rounding_changes_by_more_than_1_percent_warns(steps):
    p = Parameters(nx=4, ny=4, duration=steps * 1e-8, sample_interval=1e-8)
    n = round(p.duration / p.time_step)  # the steps the engine runs
    change = abs(n * p.time_step - p.duration) / p.duration
    assume(abs(change - 0.01) > 1e-9)  # not on the edge, where the last bit decides
    warned = [w for w in parameter_warnings(p) if w.startswith("duration:")]
    assert bool(warned) == (change > 0.01)
    if warned:
        assert f"it is taken as {n} step" in warned[0]


@given(steps=st.lists(st.integers(0, 50), max_size=6), jitter=st.floats(-0.4, 0.4))
def test_snapshot_times_on_one_step_warn(steps, jitter):
    p = Parameters(nx=4, ny=4, snapshot_times=tuple((s + jitter) * 1e-8 for s in steps if s + jitter >= 0))
    taken = {round(t / p.time_step) for t in p.snapshot_times}
    warned = [w for w in parameter_warnings(p) if w.startswith("snapshot_times:")]
    assert bool(warned) == (len(taken) < len(p.snapshot_times))


@given(mu_s=st.floats(0.01, 3.0), mu_d=st.floats(0.0, 3.0))
def test_mu_d_above_mu_s_warns(mu_s, mu_d):
    p = Parameters(nx=4, ny=4, mu_s_mean=mu_s, mu_d_mean=mu_d)
    assert any("mu_d_mean" in w for w in parameter_warnings(p)) == (mu_d > mu_s)


def test_a_warning_is_one_line_once_and_the_run_goes_on(tmp_path, capsys):
    assert main(["run", *TINY, "--quiet", "--set", "mu_d_mean=1.5", "--out", str(tmp_path / "r")]) == 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("springblock: warning: mu_d_mean (1.5) is above mu_s_mean")
    assert (tmp_path / "r" / "result.nc").exists()


def test_a_snapshot_after_the_end_of_a_run_warns_after_the_run(tmp_path):
    warned = []
    tiny = ["n=6", "kinetic_duration='2e-5 s'", "snapshot_times=[1e-5, 1.0]"]
    run_in_directory(None, tmp_path / "r", overrides=tiny, warn=warned.append)
    assert warned == [warned[0]] and warned[0].startswith("snapshot_times: 1 s is after the end of the run")


@pytest.mark.parametrize(
    "args",
    [
        ["run", "--out", ""],
        ["sweep", "s.toml", "--out", ""],
        ["movie", "--out", ""],
        ["movie", "--out", "m.gif", "--save-result", " "],
        ["surface", "show", "smooth", "--out", ""],
        ["surface", "show", "smooth", "--export", ""],
        ["paper", "fig1a", "--out", ""],
    ],
)
def test_an_empty_output_name_is_refused_by_every_command(args, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(args) == 2
    assert "expected a file or folder name" in one_line_error(capsys.readouterr().err)
    assert not list(tmp_path.iterdir())


def test_a_finished_run_is_replaced_only_with_force(tmp_path, capsys):
    out = tmp_path / "r"
    assert main(["run", *TINY, "--quiet", "--out", str(out)]) == 0
    before = files_of(out)
    assert main(["run", *TINY, "--quiet", "--seed", "4", "--out", str(out)]) == 2
    assert "holds the files of an earlier run" in one_line_error(capsys.readouterr().err)
    assert files_of(out) == before
    assert main(["run", *TINY, "--quiet", "--seed", "4", "--out", str(out), "--force"]) == 0
    assert "seed = 4" in (out / "config.toml").read_text()


def test_the_run_compiles_its_kernels_first_with_the_same_types(tmp_path):
    """The wall time excludes compilation: after compile_kernels, the run itself adds no
    specialisation of the kernel (it would compile it, inside its wall time)."""
    from springblock.engine import kernels as K
    from springblock.engine.run import Run

    advance = K.kernels(False)["advance"]
    for p in (
        Parameters(nx=6, ny=5, kinetic_duration=2e-5),
        Parameters(nx=6, ny=6, duration=3e-5, damping_mode="relative", snapshot_times=(1e-5,)),
    ):
        assert compile_kernels(p, False) >= 0.0
        known = set(advance.signatures)
        Run(p, parallel=False).run()
        assert set(advance.signatures) == known


def test_the_compile_notice_names_its_time(tmp_path, monkeypatch):
    import springblock.rundir as rundir

    monkeypatch.setattr(rundir, "kernels_cached", lambda parallel, friction_law=0: False)
    notes = []
    tiny = ["n=6", "kinetic_duration='2e-5 s'"]
    done = run_in_directory(None, tmp_path / "r", overrides=tiny, notice=notes.append)
    assert notes[0] == "compiling kernels (first run only)..."
    assert notes[1].startswith("kernels compiled in ") and "not counted in the run's wall time" in notes[1]
    assert done.result.stats["wall_time"] < 30


# ----- 5. the environment ----------------------------------------------------------------------

_stray = st.binary(min_size=1, max_size=6).filter(
    lambda b: b"/" not in b and b"\0" not in b and b not in (b".", b"..")
)


@settings(max_examples=4, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(name=_stray)
def test_any_folder_name_works_and_is_recorded_so_that_the_command_repeats(name, tmp_path_factory, capsys):
    out = os.path.join(tmp_path_factory.mktemp("names"), os.fsdecode(name))
    argv = ["run", *TINY, "--out", out]
    assert main(argv) == 0
    printed = capsys.readouterr().out
    printed.encode("utf-8")  # stray bytes are shown as \xNN
    folder = Path(out)
    assert sorted(p.name for p in folder.iterdir()) == sorted(OUTPUTS)
    config = tomllib.loads((folder / "config.toml").read_bytes().decode("utf-8"))  # valid UTF-8 TOML
    assert config["mesh"]["nx"] == 6
    assert f"command: {command_line(argv)}" in (folder / "summary.txt").read_text(encoding="utf-8")
    # the recorded command line gives the same arguments back to a shell
    again = subprocess.run(
        ["bash", "-c", 'printf "%s\\0" ' + command_line(argv).removeprefix("springblock ")],
        capture_output=True,
        check=True,
    ).stdout.split(b"\0")[:-1]
    assert again == [os.fsencode(a) for a in argv]


def test_a_folder_name_of_stray_bytes_in_a_fresh_interpreter(tmp_path):
    proc = subprocess.run(
        [sys.executable, "-m", "springblock", "run", *TINY, "--out", b"r\xff\xfe"],
        cwd=tmp_path,
        capture_output=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == b""
    assert b"results in r\\xff\\xfe/" in proc.stdout
    assert sorted(p.name for p in (tmp_path / os.fsdecode(b"r\xff\xfe")).iterdir()) == sorted(OUTPUTS)


@given(width=st.integers(1, 2**31 - 1), height=st.integers(1, 2**31 - 1))
@settings(max_examples=40, deadline=None)
def test_an_image_of_any_other_size_is_one_error_from_its_header(width, height, tmp_path_factory):
    from springblock.surface import from_file

    if (width, height) == (6, 6):
        return
    path = tmp_path_factory.mktemp("img") / "m.png"
    path.write_bytes(png_header(width, height))
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # Pillow's decompression-bomb warning would fail here
        with pytest.raises(ConfigError) as err:
            from_file(path, 6, 6)
    assert f"image is {width} x {height} pixels" in str(err.value)


def test_an_image_of_the_mesh_size_is_read_whatever_pillows_limit(tmp_path, monkeypatch):
    from PIL import Image

    from springblock.surface import from_file

    Image.new("L", (6, 4), 0).save(tmp_path / "m.png")
    monkeypatch.setattr(Image, "MAX_IMAGE_PIXELS", 10)  # as if 6 x 4 were a huge image
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert from_file(tmp_path / "m.png", 6, 4).all()
    assert Image.MAX_IMAGE_PIXELS == 10  # Pillow's setting is left as it was


@pytest.mark.parametrize("title", ["漢字 😀 mask", "a$\\foo$b", "x\udcffy", "$$", "\\"])
def test_any_title_is_drawn_without_warning_or_error(title, tmp_path):
    from springblock.viz.plot import literal, new_figure, save_figure

    fig = new_figure(2, 2)
    fig.suptitle(literal(title))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        save_figure(fig, tmp_path / "t.png")
    assert (tmp_path / "t.png").read_bytes()[:4] == b"\x89PNG"


def test_a_mask_named_in_another_script_runs_without_warnings(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    np.save(tmp_path / "漢字$x$.npy", np.ones((6, 6), bool))
    assert main(["run", *TINY, "--quiet", "--set", "surface=mask:file=漢字$x$.npy", "--out", "r"]) == 0
    assert main(["surface", "show", "漢字$x$.npy", "--n", "6", "--out", "s.png"]) == 0
    assert capsys.readouterr().err == ""


def test_a_refused_or_interrupted_run_leaves_no_folder_it_created(tmp_path, monkeypatch, capsys):
    from springblock.engine.run import Run

    out = tmp_path / "a" / "b" / "c"
    assert main(["run", *TINY, "--threads", "100000", "--out", str(out)]) == 2
    assert not (tmp_path / "a").exists()

    def interrupted(self, *args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(Run, "run", interrupted)
    assert main(["run", *TINY, "--out", str(out)]) == 130
    assert not (tmp_path / "a").exists()
    (tmp_path / "a").mkdir()
    assert main(["run", *TINY, "--out", str(out)]) == 130
    assert list(tmp_path.iterdir()) == [tmp_path / "a"] and not list((tmp_path / "a").iterdir())  # not ours
    assert capsys.readouterr().err.count("springblock: interrupted") == 2


def test_surface_show_writes_nothing_when_a_format_is_refused(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["surface", "show", "smooth", "--n", "6", "--out", "s.png", "--export", "m.jpg"]) == 2
    assert main(["surface", "show", "smooth", "--n", "6", "--out", "s.foo", "--export", "m.npy"]) == 2
    assert not list(tmp_path.iterdir())
    assert main(["surface", "show", "smooth", "--n", "6", "--out", "pic", "--export", "m.png"]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.png", "pic"]  # as named, no temporary left
    assert (tmp_path / "pic").read_bytes()[:4] == b"\x89PNG"


# ----- 5. signals: a sweep stopped by Ctrl-C or SIGTERM ----------------------------------------


def lingering_task(job):
    """A run of the sweep below; the last one writes its result, stops the sweep (Ctrl-C to the
    main process) once the other two have written theirs, and lingers: the sweep is stopped while
    a finished run has not been reported."""
    from springblock.studies.sweep import run_task

    row = run_task(job)
    if job.spec.params.pressure > 6e4:
        runs = Path(job.path).parent
        deadline = time.monotonic() + 60
        while len(list(runs.glob("*.nc"))) < 3 and time.monotonic() < deadline:
            time.sleep(0.02)
        os.kill(os.getppid(), signal.SIGINT)
        time.sleep(120)
    return row


def test_an_interrupted_sweep_stops_its_workers_at_once_and_lists_what_they_finished(tmp_path, capfd):
    from springblock.studies.executors import LocalExecutor
    from springblock.studies.sweep import load_sweep, run_sweep

    (tmp_path / "s.toml").write_text(TINY_SWEEP_BASE + "\n[grid]\n'load.pressure' = [5e4, 6e4, 7e4]\n")
    sweep = load_sweep(tmp_path / "s.toml")
    executor = LocalExecutor(2)
    t0 = time.monotonic()
    # Ctrl-C raises KeyboardInterrupt, also where the tests run as a background job, which
    # inherits SIGINT ignored (Python then installs no handler of its own)
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        with pytest.raises(KeyboardInterrupt):
            run_sweep(sweep, tmp_path / "st", executor=executor, task=lingering_task)
    finally:
        signal.signal(signal.SIGINT, previous)
    executor.terminate()  # what the command does for the executor it made
    assert time.monotonic() - t0 < 60  # not the 120 s of the lingering run
    assert [r["status"] for r in summary_rows(tmp_path / "st")] == ["done", "done", "done"]
    assert "Traceback" not in capfd.readouterr().err  # nor from a worker


def _stopped_sweep(tmp_path, args, how, until=2):
    """Run ``springblock sweep`` with one endless run, stop it by ``how`` ("group": Ctrl-C at a
    terminal, "int": SIGINT to the main process, "term": SIGTERM) once ``until`` runs are done."""
    endless = "[[runs]]\n'run.duration' = '60 s'\n'run.sample_interval' = '1e-3 s'\n"  # hours
    short = "".join(f"[[runs]]\n'run.duration' = '{t}'\n" for t in ("2e-5 s", "3e-5 s"))
    (tmp_path / "s.toml").write_text(TINY_SWEEP_BASE + short + endless)
    proc = subprocess.Popen(
        [sys.executable, "-m", "springblock", "sweep", "s.toml", "--out", "st", *args],
        cwd=tmp_path,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,  # a process group of its own, as at a terminal
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    runs = tmp_path / "st" / "runs"
    deadline = time.monotonic() + 200
    while time.monotonic() < deadline and proc.poll() is None:
        if runs.is_dir() and len(list(runs.glob("*.nc"))) >= until:
            break
        time.sleep(0.05)
    time.sleep(0.5)  # the summary is written at most every 2 s: let it lag
    sig = signal.SIGTERM if how == "term" else signal.SIGINT
    if how == "group":
        os.killpg(proc.pid, sig)
    else:
        os.kill(proc.pid, sig)
    t0 = time.monotonic()
    out, err = proc.communicate(timeout=120)
    return proc.returncode, err, time.monotonic() - t0


@pytest.mark.parametrize("how", ["group", "int", "term"])
def test_a_stopped_sweep_is_one_line_and_its_summary_holds_every_finished_run(how, tmp_path):
    rc, err, took = _stopped_sweep(tmp_path, ["--workers", "2"], how)
    assert rc == (143 if how == "term" else 130)
    assert err.strip() == ("springblock: terminated" if how == "term" else "springblock: interrupted")
    assert took < 30
    statuses = sorted(r["status"] for r in summary_rows(tmp_path / "st"))
    assert statuses == ["done", "done", "pending"]
    assert not [
        p for p in (tmp_path / "st" / "runs").iterdir() if p.suffix == ".nc" and p.stat().st_size == 0
    ]


@pytest.mark.slow
def test_ctrl_c_with_dask_workers_is_one_line(tmp_path):
    pytest.importorskip("distributed")
    rc, err, took = _stopped_sweep(tmp_path, ["--dask-workers", "2"], "group")
    assert rc == 130 and err.strip() == "springblock: interrupted", err
    assert sorted(r["status"] for r in summary_rows(tmp_path / "st")) == ["done", "done", "pending"]


def test_sigterm_to_a_run_is_one_line_and_leaves_its_checkpoint(tmp_path):
    out = tmp_path / "r"
    proc = subprocess.Popen(
        [sys.executable, "-m", "springblock", "run", "--set", "n=6", "--set", "duration='1 s'"]
        + [
            "--set",
            "sample_interval='1e-4 s'",
            "--no-progress",
            "--checkpoint-every",
            "0.05",
            "--out",
            str(out),
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.monotonic() + 200
    while not (out / "checkpoint.npz").exists() and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    proc.send_signal(signal.SIGTERM)
    err = proc.communicate(timeout=60)[1]
    assert proc.returncode == 143 and err.strip().splitlines()[-1] == "springblock: terminated", err
    assert "Traceback" not in err
    assert (out / "checkpoint.npz").exists() and not (out / "result.nc").exists()


def test_a_huge_integer_in_a_fresh_interpreter_is_one_line(tmp_path):
    proc = springblock("run", "--set", f"seed={'9' * 5000}", cwd=tmp_path, timeout=120)
    assert proc.returncode == 2
    assert "more than 4300 digits" in one_line_error(proc.stderr)
    assert not list(tmp_path.iterdir())
