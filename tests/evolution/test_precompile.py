"""dogevo compile: jobs in fresh interpreters, several at once, failures named."""

import json
import subprocess
import sys

import pytest

from evolution.precompile import Job, evaluation_job, run_jobs


def _stamp_job(name, path, seconds=1.0):
    code = (f"import time; t0 = time.time(); time.sleep({seconds}); "
            f"open({str(path)!r}, 'w').write(f'{{t0}} {{time.time()}}')")
    return Job(name, code)


def test_jobs_run_at_once_and_report_in_order(tmp_path):
    """With parallel=2, two one-second jobs overlap in time (each one's start is before the other's
    end), and the result lists them in the given order."""
    a, b = tmp_path / "a", tmp_path / "b"
    out = run_jobs([_stamp_job("a", a), _stamp_job("b", b)], parallel=2)
    assert [r["job"] for r in out] == ["a", "b"]
    (sa, ea), (sb, eb) = (map(float, p.read_text().split()) for p in (a, b))
    assert sa < eb and sb < ea


def test_a_failing_job_is_named_with_its_error(tmp_path):
    """A job that raises makes run_jobs raise RuntimeError with the job's name and its last
    stderr line; the job still running beside it is stopped (it never writes its file)."""
    slow = tmp_path / "slow"
    bad = Job("broken", "raise SystemExit('no such kernel')")
    with pytest.raises(RuntimeError, match="precompile: broken: no such kernel"):
        run_jobs([_stamp_job("slow", slow, seconds=30.0), bad], parallel=2)
    assert not slow.exists()


def test_evaluation_job_refuses_an_unknown_medium_and_no_threads():
    """The medium is land or water; anything else is a ValueError naming the choices. A thread
    count below 1 is refused too (Taichi would take 0 as all cores, under another name)."""
    with pytest.raises(ValueError, match="land, water"):
        evaluation_job("air")
    with pytest.raises(ValueError, match="at least 1"):
        evaluation_job("land", threads=0)


def test_compile_command_runs_an_evaluation_per_job():
    """`dogevo compile --medium land --threads 1` runs one job (the land evaluation at one thread),
    which evaluates a genome to a finite fitness (the job asserts it), and prints one JSON list."""
    r = subprocess.run([sys.executable, "-m", "evolution.cli", "compile", "--medium", "land", "--threads", "1"],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    out = json.loads(r.stdout.strip().splitlines()[-1])
    assert [o["job"] for o in out] == ["land cpu f32 threads=1"]
