import os
import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import settings

# CI must be reproducible: the same examples every run (a failure there is then a fixed, rerunnable case).
# Locally the default profile keeps exploring new examples. `.ci/run` selects the profile.
settings.register_profile("ci", derandomize=True, database=None)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "default"))

ROOT = Path(__file__).resolve().parents[1]


def run_cli(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    """Run the ``fspgen`` command line in a process of its own (a fork of a pre-imported server: cli_child.py)."""
    import cli_child

    return cli_child.run(list(args), cwd or ROOT, timeout=600)


def spawn(cmd: list[str], **kwargs) -> subprocess.Popen:
    """Popen with SIGINT handled by default in the child, whatever this process inherited: a
    non-interactive shell starts background jobs (``make test &``, nohup) with SIGINT ignored, and
    Python keeps an inherited "ignore", so a Ctrl-C test would silently test nothing."""
    import signal

    return subprocess.Popen(cmd, preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL), **kwargs)


@pytest.fixture
def cli():
    return run_cli


def wait_running(run: Path, proc: subprocess.Popen, rows: int = 0, timeout: float = 180.0) -> None:
    """Wait for the handshake of the run ``proc`` started in ``run``: its ``run.lock`` says ``pid <its pid>
    running`` (its Ctrl-C and SIGTERM handling is in place; a killed predecessor's text does not count) and
    metrics.csv has at least ``rows`` rows; fails if the run ended first."""
    import time

    deadline = time.time() + timeout

    def ready() -> bool:
        try:
            running = (run / "run.lock").read_text().split() == ["pid", str(proc.pid), "running"]
            lines = (run / "metrics.csv").read_text().splitlines() if rows else []
        except OSError:
            return False
        return running and max(0, len(lines) - 1) >= rows

    while not ready():
        assert proc.poll() is None, f"the run ended (exit {proc.returncode}) before the handshake"
        assert time.time() < deadline, "no handshake from the run"
        time.sleep(0.005)
