"""--backend ray on a real local Ray: the same policy as the process pool, and a clear error without Ray."""

import csv
import json
import subprocess
import sys

from test_train import TINY

RUN = [*TINY, "--workers", "2", "--seed", "5"]
TIMING = {"seconds", "wall_seconds"}


def _rows(run):
    return [{k: v for k, v in r.items() if k not in TIMING} for r in csv.DictReader((run / "metrics.csv").open())]


def test_ray_backend_reproduces_the_pool(tmp_path, cli):
    pool, ray = tmp_path / "pool", tmp_path / "ray"
    assert cli("train", *RUN, "-o", str(pool)).returncode == 0
    r = cli("train", *RUN, "--backend", "ray", "-o", str(ray))  # starts a local Ray with num_cpus=2
    assert r.returncode == 0, r.stderr[-2000:]
    assert _rows(ray) == _rows(pool)
    a, b = (json.loads((d / "policy.json").read_text()) for d in (pool, ray))
    assert a["expressions"] == b["expressions"] and a["dimx"] == b["dimx"]
    assert a["meta"]["validation_return"] == b["meta"]["validation_return"]


def test_without_ray_the_error_says_how_to_install_it(tmp_path):
    code = ("import sys; sys.modules['ray'] = None; from fspgen.cli import main; "
            f"sys.exit(main(['train', *{RUN!r}, '--backend', 'ray', '-o', {str(tmp_path / 'x')!r}]))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 2 and 'pip install "fspgen[ray]"' in r.stderr and "Traceback" not in r.stderr


def test_dsp_runs_on_ray_with_its_anchor_sent_to_the_actors(tmp_path, cli):
    """DSP's anchor network travels to every worker through the backend (``Backend.share``: a pool's workers
    inherit it, Ray's actors read it from the object store), so dsp-dimx on Ray is dsp-dimx on the pool."""
    anchor = tmp_path / "anchor"
    assert cli("train", "--method", "nn-dimx", "--legs", "2", "--timesteps", "600", "--net", "8",
               "--learning-starts", "300", "--validate-every", "1", "--validate-episodes", "1",
               "-o", str(anchor)).returncode == 0
    args = ["--method", "dsp-dimx", "--legs", "2", "--iterations", "1", "--batch-size", "4", "--episodes", "1",
            "--episode-steps", "30", "--validate-episodes", "1", "--stall-steps", "20", "--max-len", "6",
            "--workers", "2", "--anchor", str(anchor), "--seed", "3"]
    pool, ray = tmp_path / "pool", tmp_path / "ray"
    assert cli("train", *args, "-o", str(pool)).returncode == 0
    r = cli("train", *args, "--backend", "ray", "-o", str(ray))
    assert r.returncode == 0, r.stderr[-2000:]
    assert _rows(ray) == _rows(pool)
    a, b = (json.loads((d / "policy.json").read_text()) for d in (pool, ray))
    assert a["expressions"] == b["expressions"] and a["meta"]["dimensions_fixed"] == 2
