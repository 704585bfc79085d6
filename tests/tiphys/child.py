"""A fresh interpreter for the tests that depend on what a process imports or how it ends."""

import os
import subprocess
import sys


def run_python(code: str, timeout: float = 300, env: dict | None = None) -> str:
    """Run ``code`` in a new Python process (``env``: variables set for it); its last line of output
    (the test fails with the process's stderr if it exits non-zero, a crash at exit included)."""
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=timeout,
                       env=None if env is None else {**os.environ, **env})
    assert r.returncode == 0, r.stderr
    return r.stdout.strip().splitlines()[-1]
