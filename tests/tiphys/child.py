"""A fresh interpreter for the tests that depend on what a process imports or how it ends."""

import subprocess
import sys


def run_python(code: str, timeout: float = 300) -> str:
    """Run ``code`` in a new Python process; its last line of output (the test fails with the
    process's stderr if it exits non-zero, a crash at exit included)."""
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=timeout)
    assert r.returncode == 0, r.stderr
    return r.stdout.strip().splitlines()[-1]
