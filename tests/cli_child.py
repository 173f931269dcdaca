"""The ``fspgen`` command line in a child of a pre-imported server process.

A test that runs ``python -m fspgen.cli train ...`` pays for a fresh interpreter importing torch, gymnasium,
stable-baselines3 and sympy: about 3 CPU-seconds a call, and the suite makes ~150 such calls. A
multiprocessing *forkserver* imports them once per test worker; every call is a fresh fork of that server, so
it starts from the same clean, single-threaded state a new interpreter would reach after those imports (no
state from earlier tests: the server never runs a test), with this test's environment, working directory and
arguments. The child runs the same ``fspgen.cli.main`` as the console entry point, with its stdout and stderr
in files, and exits through ``sys.exit`` semantics (multiprocessing turns ``SystemExit(code)`` into the
exit code).

JAX and Ray are not pre-imported (they start threads at import; a fork must not carry threads), so a command
that uses them imports them in its own child, as a fresh process would.

``FSPGEN_TEST_FRESH_PROCESS=1`` runs every call in a new interpreter instead (the exact console entry point).
"""

from __future__ import annotations

import atexit
import multiprocessing
import os
import signal
import subprocess
import sys
import tempfile
from pathlib import Path

PRELOAD = ["fspgen.cli", "fspgen.train.fsp.trainer", "fspgen.train.linear.trainer", "fspgen.train.dsp.trainer",
           "fspgen.train.nn.trainer", "fspgen.train.nn.engine_sb3", "fspgen.export", "fspgen.harness.verify",
           "fspgen.evaluation", "sympy", "cli_child"]
"""What a server imports before it forks: the modules nearly every command loads."""

_context: multiprocessing.context.BaseContext | None = None


def _server() -> multiprocessing.context.BaseContext:
    global _context
    if _context is None:
        _context = multiprocessing.get_context("forkserver")
        _context.set_forkserver_preload(PRELOAD)
    return _context


def _main(args: list[str], cwd: str, env: dict[str, str], out: str, err: str) -> None:
    """The child: this test's environment and folder, fds 1/2 into files, then the command line."""
    os.environ.clear()
    os.environ.update(env)
    os.chdir(cwd)
    for fd, path in ((1, out), (2, err)):
        target = os.open(path, os.O_WRONLY | os.O_TRUNC)
        os.dup2(target, fd)
        os.close(target)
    null = os.open(os.devnull, os.O_RDONLY)
    os.dup2(null, 0)
    os.close(null)
    sys.stdin = open(0, closefd=False)  # noqa: SIM115 - the process's own streams, as a fresh interpreter has
    sys.stdout = open(1, "w", encoding="utf-8", closefd=False)  # noqa: SIM115
    sys.stderr = open(2, "w", encoding="utf-8", closefd=False)  # noqa: SIM115
    sys.argv = ["fspgen", *args]
    # the signals as a fresh interpreter has them, whatever the server inherited (a pytest-xdist worker can
    # start it with SIGINT ignored: Ctrl-C would then not reach the run)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    signal.signal(signal.SIGINT, signal.default_int_handler)
    from fspgen.cli import main

    try:
        code = main(args)
    finally:
        atexit._run_exitfuncs()  # what the interpreter runs at exit (a forkserver child leaves by os._exit)
        sys.stdout.flush()
        sys.stderr.flush()
    sys.exit(code)


class Started:
    """A command line started in a fork of the server, with the part of ``Popen`` the tests use; its stdout and
    stderr go to files in a folder of its own."""

    def __init__(self, args: list[str], cwd: Path) -> None:
        self.args = ["fspgen", *args]
        self._tmp = tempfile.TemporaryDirectory(prefix="fspgen-cli-")
        self.out, self.err = Path(self._tmp.name) / "stdout", Path(self._tmp.name) / "stderr"
        self.out.touch()
        self.err.touch()
        self.child = _server().Process(target=_main, args=(list(args), str(cwd), dict(os.environ), str(self.out),
                                                           str(self.err)))
        self.child.start()
        self.pid = self.child.pid

    def send_signal(self, sig: int) -> None:
        os.kill(self.pid, sig)

    def poll(self) -> int | None:
        return self.child.exitcode

    def wait(self, timeout: float | None = None) -> int:
        """The exit code (-N for a signal N, as Popen's), once the command ended within ``timeout``."""
        self.child.join(timeout)
        if self.child.exitcode is None:
            raise subprocess.TimeoutExpired(self.args, timeout)
        return self.child.exitcode

    def outputs(self) -> tuple[str, str]:
        """Its stdout and stderr; the files go with this call."""
        try:
            return self.out.read_text(errors="replace"), self.err.read_text(errors="replace")
        finally:
            self._tmp.cleanup()


def start(args: list[str], cwd: Path) -> "Started | subprocess.Popen":
    """``fspgen ARGS`` started in ``cwd`` and left running, its output discarded (the kill-and-resume tests)."""
    if os.environ.get("FSPGEN_TEST_FRESH_PROCESS"):
        return subprocess.Popen([sys.executable, "-m", "fspgen.cli", *args], cwd=cwd, stdout=subprocess.DEVNULL,
                                stderr=subprocess.DEVNULL, preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    return Started(args, cwd)


def run(args: list[str], cwd: Path, timeout: float) -> subprocess.CompletedProcess:
    """``fspgen ARGS`` run in ``cwd``; its exit code and output, as ``subprocess.run`` gives them."""
    if os.environ.get("FSPGEN_TEST_FRESH_PROCESS"):
        return subprocess.run([sys.executable, "-m", "fspgen.cli", *args], capture_output=True, text=True,
                              cwd=cwd, timeout=timeout)
    started = Started(args, cwd)
    try:
        code = started.wait(timeout)
    except subprocess.TimeoutExpired:
        started.child.kill()
        started.child.join()
        started.outputs()
        raise
    return subprocess.CompletedProcess(started.args, code, *started.outputs())
