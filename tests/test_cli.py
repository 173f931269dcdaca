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
    ev = json.loads(r.stdout)
    assert r.returncode == 0 and ev["distance_mean"] > 3 and 0 < ev["effort_mean"] <= 1 and 0 <= ev["saturated"] <= 1
    r = cli("verify", str(p), "--seeds", "1")
    assert r.returncode == 0 and "all checks passed" in r.stdout
    r = cli("bench", str(p), "--repeats", "3", "--json")
    ns = json.loads(r.stdout)["ns_per_step"]
    assert r.returncode == 0 and ns["c_host_O2"] > 0 and ns["c_host_O2_fast"] > 0
    assert 0 < ns["c_floor"] < ns["python_export"]  # loads and stores only, the C loop without arithmetic


def test_env_with_impossible_legs(cli):
    r = cli("env", "--legs", "7")
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "legs must be" in r.stderr


def test_eval_in_fresh_worlds_depends_on_the_seed_alone(tmp_path, cli):
    """--fresh-world: every episode in a new Box2D world (as training sees it), so an episode's outcome does not
    depend on the ones before it; by default 2 legs reuse one world, as BipedalWalker-v3 does."""
    import json

    p = tmp_path / "gait2.json"
    hand_gait(2).save(p)

    def run(*args: str) -> dict:
        return json.loads(cli("eval", str(p), "--json", *args).stdout)

    two = run("--episodes", "2", "--seed", "1000", "--fresh-world")
    second = run("--episodes", "1", "--seed", "1001", "--fresh-world")
    assert two["fresh_world"] is True and run("--episodes", "1")["fresh_world"] is False
    # the mean of seeds 1000 and 1001 needs seed 1001's outcome unchanged after seed 1000 ran in the same env
    first = run("--episodes", "1", "--seed", "1000", "--fresh-world")
    assert two["distance_mean"] == (first["distance_mean"] + second["distance_mean"]) / 2
