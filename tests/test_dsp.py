"""DSP and DSP w/ Dim-X: one dimension at a time beside a TD3 anchor, automated end to end."""

import csv
import json
import signal
import subprocess
import sys
import time

from conftest import spawn

# --stall-steps 20: the held-out episodes of an untrained anchor end once it stands still, not at 1000 steps
DSP = ["--legs", "4", "--iterations", "1", "--batch-size", "8", "--episodes", "1", "--episode-steps", "60",
       "--validate-episodes", "1", "--workers", "1", "--max-len", "10", "--stall-steps", "20"]


def test_dsp_dimx_trains_its_anchor_then_fixes_both_dimensions(tmp_path, cli):
    out = tmp_path / "run"
    r = cli("train", "--method", "dsp-dimx", *DSP, "--anchor-timesteps", "1200", "--anchor-net", "32,32",
            "-o", str(out))
    assert r.returncode == 0, r.stderr[-2000:]
    doc = json.loads((out / "policy.json").read_text())
    assert doc["format"] == "fspgen-policy" and len(doc["expressions"]) == 2 and doc["dimx"]["enabled"]
    assert doc["meta"]["dimensions_fixed"] == 2 and (out / "anchor" / "policy.json").exists()
    anchor_steps = json.loads((out / "anchor" / "policy.json").read_text())["meta"]["env_steps"]
    own = sum(int(row["env_steps"]) for row in csv.DictReader((out / "metrics.csv").open()))
    assert anchor_steps >= 1200 and doc["meta"]["env_steps"] == anchor_steps + own  # the anchor's work is the run's
    assert cli("eval", str(out / "policy.json"), "--episodes", "1").returncode == 0
    assert cli("bench", str(out / "policy.json"), "--repeats", "2").returncode == 0


def test_dsp_with_a_given_anchor_resumes_and_refuses_a_wrong_one(tmp_path, cli):
    anchor = tmp_path / "anchor"
    assert cli("train", "--method", "nn", "--legs", "2", "--timesteps", "1000", "--validate-every", "1",
               "--validate-episodes", "1", "-o", str(anchor)).returncode == 0
    out = tmp_path / "dsp"
    args = [*DSP[:1], "2", *DSP[2:]]
    # 20 iterations a dimension: the interrupt lands mid-run however fast the machine; the resume asks for 2
    cmd = [sys.executable, "-m", "fspgen", "train", "--method", "dsp", *args, "--iterations", "20", "--anchor",
           str(anchor), "-o", str(out)]
    proc = spawn(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 120
    while not (out / "metrics.csv").exists() and time.time() < deadline:
        time.sleep(0.02)
    proc.send_signal(signal.SIGINT)
    stdout, _ = proc.communicate(timeout=120)
    assert proc.returncode == 130, stdout[-1500:]  # interrupted in its first dimension
    r = cli("train", "--method", "dsp", *args, "--iterations", "2", "--anchor", str(anchor), "--resume", "-o", str(out))
    assert r.returncode == 0, r.stderr[-2000:]
    doc = json.loads((out / "policy.json").read_text())
    assert len(doc["expressions"]) == 4 and doc["meta"]["dimensions_fixed"] == 4
    # a time budget is a cap: it cuts the run, which says so and how to finish it
    timed = tmp_path / "timed"
    r = cli("train", "--method", "dsp", *args, "--iterations", "1000", "--time-budget", "0.05", "--anchor",
            str(anchor), "-o", str(timed))
    assert r.returncode == 0 and "cut by the time budget of 0.05 min after 0 of 4 dimensions" in r.stdout, r.stdout
    assert "resume to finish" in r.stdout and not (timed / "policy.json").exists()
    wrong = cli("train", "--method", "dsp-dimx", *args, "--anchor", str(anchor), "-o", str(tmp_path / "w"))
    assert wrong.returncode == 2 and "needs a 2-leg nn-dimx" in wrong.stderr
