"""Compilers and emulators: finding them, and building the exported C with the strict flags."""

from __future__ import annotations

import ctypes
import shutil
import subprocess
from pathlib import Path

import numpy as np

from ..errors import FspgenError

STRICT_FLAGS = ["-std=c99", "-Wall", "-Wextra", "-Wpedantic", "-Wdouble-promotion", "-Wfloat-conversion", "-Werror"]
APT_HINT = "install it with: apt-get install -y {pkg} (or run `make test`, which installs the toolchains)"


def require(tool: str, package: str) -> str:
    """Absolute path of ``tool`` or a FspgenError naming the Debian package to install."""
    path = shutil.which(tool)
    if path is None:
        raise FspgenError(f"{tool} not found; " + APT_HINT.format(pkg=package))
    return path


def run(cmd: list[str], what: str, cwd: Path | None = None, timeout: float = 300) -> str:
    """Run a build/emulator command; its failure becomes one FspgenError line (plus the tool's first error)."""
    try:
        proc = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        raise FspgenError(f"{what} timed out after {timeout:.0f} s") from None
    if proc.returncode != 0:
        first = next((ln for ln in (proc.stderr + proc.stdout).splitlines() if ln.strip()), "no output")
        raise FspgenError(f"{what} failed (exit {proc.returncode}): {first}")
    return proc.stdout


def build_shared(c_file: Path, out: Path, cc: str = "gcc") -> Path:
    """Compile an exported controller into a host shared library with the strict flags."""
    require(cc, "gcc")
    run([cc, *STRICT_FLAGS, "-O2", "-fPIC", "-shared", str(c_file), "-o", str(out), "-lm"], f"{cc} {c_file.name}")
    return out


ARDUINO_HARDWARE = Path("/usr/share/arduino/hardware")   # Debian's arduino-core-avr
ARDUINO_BUILDER_DIR = Path("/usr/share/arduino-builder")  # its platform.txt names arduino-ctags
BOARDS = {"uno": "arduino:avr:uno", "mega": "arduino:avr:mega:cpu=atmega2560"}


def arduino_compile(sketch: Path, libraries: Path, board: str, build_dir: Path) -> str:
    """Build ``sketch`` headless with Debian's arduino-builder; returns its size report.

    Debian 12's arduino-core-avr 1.8.7 uses ``DECIMAL_DIG`` in WString.cpp, which its avr-gcc 5.4
    does not define for C++, so the core fails to build as packaged: the flag supplies avr's value
    (float and double are both 32-bit there)."""
    require("arduino-builder", "arduino-builder arduino-core-avr")
    if not ARDUINO_HARDWARE.is_dir():
        raise FspgenError(f"{ARDUINO_HARDWARE} not found; " + APT_HINT.format(pkg="arduino-core-avr"))
    build_dir.mkdir(parents=True, exist_ok=True)
    out = run(["arduino-builder", "-compile", "-hardware", str(ARDUINO_HARDWARE), "-hardware", str(ARDUINO_BUILDER_DIR),
               "-tools", str(ARDUINO_BUILDER_DIR), "-libraries", str(libraries), "-fqbn", BOARDS[board],
               "-build-path", str(build_dir), "-prefs", "compiler.cpp.extra_flags=-DDECIMAL_DIG=9", str(sketch)],
              f"arduino-builder {sketch.name} for {board}")
    return "\n".join(ln for ln in out.splitlines() if ln.startswith(("Sketch uses", "Global variables")))


class HostController:
    """An exported C controller loaded with ctypes: ``controller(obs, t) -> action``."""

    def __init__(self, library: Path, prefix: str, act_dim: int) -> None:
        lib = ctypes.CDLL(str(library))
        self._step = getattr(lib, f"{prefix}_step")
        self._step.argtypes = [ctypes.c_uint32, ctypes.POINTER(ctypes.c_float), ctypes.POINTER(ctypes.c_float)]
        self._step.restype = None
        self._act = np.zeros(act_dim, dtype=np.float32)
        self._lib = lib

    def __call__(self, obs: np.ndarray, t: int) -> np.ndarray:
        o = np.ascontiguousarray(obs, dtype=np.float32)
        self._step(ctypes.c_uint32(t), o.ctypes.data_as(ctypes.POINTER(ctypes.c_float)),
                   self._act.ctypes.data_as(ctypes.POINTER(ctypes.c_float)))
        return self._act.astype(np.float64)
