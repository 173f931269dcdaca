"""The command line end to end on the hand-written gait."""

import json

from fspgen.gaits import hand_gait


def test_help_lists_every_command(cli):
    r = cli("--help")
    assert r.returncode == 0
    for cmd in ("train", "eval", "show", "export", "verify", "mcu", "bench", "env"):
        assert cmd in r.stdout


def test_env_render_show_eval_verify_bench(tmp_path, cli):
    r = cli("env", "--legs", "8", "--render", str(tmp_path / "w.gif"), "--steps", "20")
    assert r.returncode == 0 and "obs_dim" in r.stdout and (tmp_path / "w.gif").stat().st_size > 1000
    p = tmp_path / "p.json"
    hand_gait(4).save(p)
    r = cli("show", str(p), "--latex")
    assert r.returncode == 0 and "hip" in r.stdout and "LaTeX" in r.stdout and "leg   3" in r.stdout
    r = cli("eval", str(p), "--episodes", "2", "--json")
    assert r.returncode == 0 and json.loads(r.stdout)["distance_mean"] > 3
    r = cli("verify", str(p), "--seeds", "1")
    assert r.returncode == 0 and "all checks passed" in r.stdout
    r = cli("bench", str(p), "--repeats", "3", "--json")
    ns = json.loads(r.stdout)["ns_per_step"]
    assert r.returncode == 0 and ns["c_host_O2"] > 0 and ns["c_host_O2_fast"] > 0
    assert 0 < ns["c_floor"] < ns["python_export"]  # loads and stores only, the C loop without arithmetic


def test_env_with_impossible_legs(cli):
    r = cli("env", "--legs", "7")
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "legs must be" in r.stderr
