"""Faults and bad input: every fault tried here gets a one-line error naming the file or value and
a non-zero exit, or a clean stop, and leaves what was on disk whole (docs/faults.md lists them)."""

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from evolution.cli import main
from evolution.config import ConfigError, EvolveConfig, load_config
from evolution.optim import make_optimizer
from evolution.optim.base import CheckpointError, previous_checkpoint
from evolution.run import evolve

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
TINY = dict(task="walk", population=6, generations=2, hidden=(4,), episode_s=0.1)


def _log(path):
    with open(path) as f:
        return [{k: v for k, v in json.loads(line).items() if k != "elapsed_s"} for line in f if line.strip()]


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    d = tmp_path_factory.mktemp("faults") / "run"
    evolve(EvolveConfig(**TINY), str(d))
    return d


def _resume(d, capsys, generations=3):
    code = main(["evolve", "walk", "--generations", str(generations), "--out", str(d), "--resume"])
    return code, capsys.readouterr().err


def _copy(src, dst):
    dst.mkdir()
    for f in src.iterdir():
        if f.is_file():
            (dst / f.name).write_bytes(f.read_bytes())
    return dst


def test_a_truncated_checkpoint_is_named_and_the_previous_one_kept(run_dir, tmp_path, capsys):
    """A checkpoint cut in half: --resume is a one-line error naming it and the intact previous
    checkpoint (generation 1, kept beside it by every save), exit 2, no traceback."""
    d = _copy(run_dir, tmp_path / "r")
    ck = d / "checkpoint.npz"
    ck.write_bytes(ck.read_bytes()[: len(ck.read_bytes()) // 2])
    code, err = _resume(d, capsys)
    assert code == 2 and str(ck) in err and "damaged" in err and err.count("\n") == 1
    assert previous_checkpoint(str(ck)) in err
    with np.load(previous_checkpoint(str(ck))) as z:
        assert int(z["generation"]) == 1


def test_a_changed_checkpoint_fails_its_checksum(tmp_path):
    """A checkpoint whose arrays were changed after it was written (a valid file, a wrong state)
    is refused by its checksum; one from another optimiser or dimension is refused as foreign."""
    opt = make_optimizer("rcga", 8, seed=0, pop_size=6)
    opt.tell(opt.ask(), np.arange(len(opt.ask()), dtype=float))
    path = tmp_path / "c.npz"
    opt.save(str(path))
    with np.load(path) as z:
        d = {k: z[k] for k in z.files}
    d["best_f"] = np.asarray(-1e9)
    np.savez(path, **d)
    with pytest.raises(CheckpointError, match="checksum"):
        make_optimizer("rcga", 8, seed=0, pop_size=6).load(str(path))
    opt.save(str(path))
    with pytest.raises(CheckpointError, match="not this run's checkpoint"):
        make_optimizer("rcga", 9, seed=0, pop_size=6).load(str(path))


def test_a_kill_between_the_checkpoints_renames_resumes_exactly(run_dir, tmp_path, capsys):
    """A stop after save moved the old checkpoint aside but before the new one took its place
    (checkpoint.npz missing, checkpoint.prev.npz there): --resume continues from the previous one
    and ends with the log of the run that was never interrupted."""
    d = _copy(run_dir, tmp_path / "r")
    os.replace(d / "checkpoint.npz", d / "scratch.npz")
    code, err = _resume(d, capsys)
    assert code == 0, err
    whole = tmp_path / "whole"
    evolve(EvolveConfig(**{**TINY, "generations": 3}), str(whole))
    assert _log(d / "log.jsonl") == _log(whole / "log.jsonl")


def test_a_failed_checkpoint_write_leaves_the_old_files_whole(run_dir, tmp_path, monkeypatch):
    """Disk full while the run's files are written (the OSError injected into numpy's writer): the
    error reaches the caller, the files that were there are byte for byte as before, no temporary
    file is left, and a resume then ends with the uninterrupted run's log."""
    import evolution.optim.base as base

    d = _copy(run_dir, tmp_path / "r")
    before = {f.name: f.read_bytes() for f in d.iterdir() if f.suffix in (".npz", ".jsonl")}

    def full(*a, **k):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(base.np, "savez", full)
    with pytest.raises(OSError, match="No space left"):
        evolve(EvolveConfig(**{**TINY, "generations": 3}), str(d), resume=True)
    monkeypatch.undo()
    assert {f.name: f.read_bytes() for f in d.iterdir() if f.suffix in (".npz", ".jsonl")} == before
    assert not [f for f in os.listdir(d) if ".tmp" in f]
    evolve(EvolveConfig(**{**TINY, "generations": 3}), str(d), resume=True)
    whole = tmp_path / "whole"
    evolve(EvolveConfig(**{**TINY, "generations": 3}), str(whole))
    assert _log(d / "log.jsonl") == _log(whole / "log.jsonl")


def test_a_read_only_run_directory_is_a_one_line_error(run_dir, tmp_path, capsys):
    """Resuming into a directory that cannot be written: one line naming the problem, exit 2."""
    if os.geteuid() == 0:
        pytest.skip("root writes into read-only directories")
    d = _copy(run_dir, tmp_path / "r")
    os.chmod(d, 0o500)
    try:
        code, err = _resume(d, capsys)
    finally:
        os.chmod(d, 0o700)
    assert code == 2 and err.count("\n") == 1


def test_nan_in_a_config_is_named(tmp_path):
    """A config number that is NaN or infinite is a ConfigError naming the field and the file."""
    p = tmp_path / "c.toml"
    for text, field in (("sigma0 = nan\n", "sigma0"), ("mutation_sigma = inf\n", "mutation_sigma")):
        p.write_text(text)
        with pytest.raises(ConfigError, match=f"{field} must be a finite number") as e:
            load_config(str(p))
        assert str(p) in str(e.value)


def test_no_nan_reaches_the_optimiser(tmp_path):
    """Diverged worlds give NaN fitness; told NaN and inf values, every optimiser ranks them worst,
    keeps a finite best, and its state holds no NaN."""
    for name, kw in (("rcga", {"pop_size": 6}), ("pso", {"pop_size": 6}), ("cma", {"pop_size": 6}),
                     ("openai-es", {"pop_size": 6})):
        opt = make_optimizer(name, 5, seed=0, **kw)
        for _ in range(3):
            X = opt.ask()
            f = np.arange(len(X), dtype=float)
            f[0], f[1] = np.nan, np.inf
            opt.tell(X, f)
        assert np.isfinite(opt.best[1])
        for k, v in opt.state_dict().items():
            if np.asarray(v).dtype.kind == "f":
                assert not np.any(np.isnan(v)), (name, k)


def test_sigint_stops_evolve_cleanly_and_says_how_to_resume(tmp_path):
    """SIGINT during `dogevo evolve`: exit 130, one line saying the run's files are whole and how to
    continue, no traceback; the resumed run then completes."""
    d = tmp_path / "r"
    conf = tmp_path / "c.toml"
    conf.write_text('hidden = [4]\nepisode_s = 0.5\ninit = "neutral"\ntrain_starts = 0\nvalidation_starts = 0\n')
    cmd = [sys.executable, "-m", "evolution.cli", "evolve", "walk", "--population", "6", "--generations", "200",
           "--config", str(conf), "--out", str(d)]
    # SIGINT at its default in the child, as at a terminal: a shell that starts the tests in the
    # background (``&`` without job control) hands its children SIGINT ignored
    p = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    t0 = time.time()
    while not (d / "checkpoint.npz").exists() and time.time() - t0 < 300:
        time.sleep(0.2)
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=120)
    assert p.returncode == 130
    assert "interrupted" in err and "--resume" in err and "Traceback" not in err
    r = subprocess.run([sys.executable, "-m", "evolution.cli", "evolve", "walk", "--generations", "2", "--out",
                        str(d), "--resume"], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-500:]


def test_an_internal_error_is_one_line_with_the_traceback_in_a_file(monkeypatch, capsys):
    """A bug (here an injected ZeroDivisionError) prints one line naming the error and the file
    that holds the full traceback, exit 3; the file has the traceback."""
    import evolution.cli as cli

    def boom(a):
        return 1 / 0

    monkeypatch.setitem(cli.COMMANDS, "tasks", boom)
    code = main(["tasks"])
    err = capsys.readouterr().err
    assert code == 3 and "internal error (ZeroDivisionError" in err and err.count("\n") == 1
    path = err.strip().rsplit(" ", 1)[-1]
    assert "Traceback" in open(path).read()
    os.remove(path)


def test_sigkill_at_random_moments_then_resume_gives_the_uninterrupted_log(tmp_path):
    """A run killed with SIGKILL at three moments drawn at random while it evolves (inside a
    generation, between its files' writes or in the middle of one) and resumed each time ends
    with the log and best genome of the run that was never interrupted, bit for bit."""
    rng = np.random.default_rng(7)
    conf = tmp_path / "c.toml"
    conf.write_text('hidden = [4]\nepisode_s = 0.2\ninit = "neutral"\ntrain_starts = 0\nvalidation_starts = 0\n')
    d = tmp_path / "killed"
    base = [sys.executable, "-m", "evolution.cli", "evolve", "walk", "--population", "6", "--generations", "12",
            "--config", str(conf), "--out", str(d)]
    for k in range(3):
        p = subprocess.Popen(base + (["--resume"] if k else []), cwd=ROOT, stdout=subprocess.DEVNULL,
                             stderr=subprocess.DEVNULL)
        t0 = time.time()
        while not (d / "checkpoint.npz").exists() and time.time() - t0 < 300:
            time.sleep(0.05)
        time.sleep(float(rng.uniform(0.0, 1.5)))
        p.kill()
        p.wait()
    r = subprocess.run(base + ["--resume"], cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-500:]
    whole = tmp_path / "whole"
    r = subprocess.run(base[:-1] + [str(whole)], cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-500:]
    assert _log(d / "log.jsonl") == _log(whole / "log.jsonl")
    with np.load(d / "best.npz") as a, np.load(whole / "best.npz") as b:
        assert np.array_equal(a["genome"], b["genome"])


@pytest.mark.parametrize("command, resume", [("reproduce", "the same command to continue"),
                                              ("arbiter", "--resume"), ("tune", "--resume"), ("ablate", None)])
def test_sigint_in_any_long_command_is_a_clean_stop(monkeypatch, capsys, tmp_path, command, resume):
    """Ctrl-C (KeyboardInterrupt) anywhere in reproduce, arbiter, tune or ablate: exit 130 and one
    line, naming how to continue where the command resumes (ablate writes its outputs only at the
    end, so it is simply run again), never a traceback."""
    import evolution.cli as cli

    def interrupted(a):
        raise KeyboardInterrupt

    monkeypatch.setitem(cli.COMMANDS, command, interrupted)
    args = {"reproduce": ["reproduce"], "arbiter": ["arbiter", "water"], "tune": ["tune", "water", "swim-to-light"],
            "ablate": ["ablate", "walk", "--grid", "gravity=9.81"]}[command]
    code = main([*args, "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert code == 130 and "interrupted" in err and err.count("\n") == 1 and "Traceback" not in err
    assert (resume in err) if resume else ("resume" not in err)
