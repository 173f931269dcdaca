"""The built wheel works outside the repository: it trains, exports, verifies and builds MCU projects.

The wheel is installed (no dependencies) into a fresh virtual environment whose only other path is
the test environment's site-packages (for numpy, torch & co.); the commands run from a temporary
directory, so neither the source tree nor the editable install can be what answers.
"""

import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _run(cmd, cwd, timeout=300):
    r = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=timeout)
    assert r.returncode == 0, f"{' '.join(map(str, cmd))}\n{r.stdout[-2000:]}\n{r.stderr[-2000:]}"
    return r


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("wheel")
    # a clean copy of the sources: an in-tree build/ may hold modules that no longer exist
    src = tmp / "src"
    shutil.copytree(ROOT, src, ignore=shutil.ignore_patterns(".venv", ".git", "runs", "build", "exports", "*.egg-info",
                                                             "__pycache__", ".pytest_cache", ".hypothesis"))
    _run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q", "-w", str(tmp / "dist"),
          str(src)], cwd=tmp)
    wheel = next((tmp / "dist").glob("fspgen-*.whl"))
    venv = tmp / "venv"
    _run([sys.executable, "-m", "venv", "--without-pip", str(venv)], cwd=tmp)
    site = next((venv / "lib").glob("python3*/site-packages"))
    _run([sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--no-index", "--target", str(site), str(wheel)],
         cwd=tmp)
    # dependencies from the test environment, without processing its .pth files (the editable install)
    (site / "deps.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    work = tmp / "work"
    work.mkdir()
    return venv / "bin" / "python", work, site


def test_wheel_holds_the_templates(installed):
    _, _, site = installed
    assert (site / "fspgen/templates/c/policy.c.j2").is_file()   # the top-level templates/, mapped in
    assert (site / "fspgen/templates/mcu/cortex-m/startup.c").is_file()


def test_installed_wheel_trains_exports_verifies_and_builds(installed):
    python, work, site = installed
    where = _run([python, "-c", "import fspgen, fspgen.export; print(fspgen.__file__)"], cwd=work).stdout.strip()
    assert where.startswith(str(site)), where
    fsp = [python, "-m", "fspgen"]
    _run([*fsp, "train", "--legs", "2", "--base-steps", "0", "--iterations", "1", "--batch-size", "4", "--episode-steps", "30",
          "--episodes", "1", "--workers", "1", "--max-len", "8", "--validate-episodes", "1", "--confirm-episodes", "2", "--fit", "none",
          "-o", "run"], cwd=work)
    _run([*fsp, "export", "--lang", "c", "run/policy.json", "-o", "out"], cwd=work)
    _run([*fsp, "export", "--lang", "python", "run/policy.json", "-o", "out"], cwd=work)
    assert {p.name for p in (work / "out").iterdir()} == {"fsp_policy.c", "fsp_policy.h", "fsp_policy.py"}
    r = _run([*fsp, "verify", "run/policy.json", "--seeds", "1"], cwd=work)
    assert "all checks passed" in r.stdout
    _run([*fsp, "mcu", "run/policy.json", "--target", "cortex-m4", "-o", "mcu"], cwd=work)
    assert (work / "mcu" / "Makefile").is_file() and (work / "mcu" / "startup.c").is_file()
