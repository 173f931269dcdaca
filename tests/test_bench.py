"""The bench scripts the README names run and print what they claim (their figures are measured elsewhere)."""

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _bench(*args):
    r = subprocess.run([sys.executable, *args], cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    return r.stdout


def test_stock_bipedal_scores_an_export_on_gymnasium_s_own_walker():
    out = _bench("bench/stock_bipedal.py", "exports/fsp-dimx-legs2", "--episodes", "1")
    assert "on BipedalWalker-v3, 1 episodes from seed 1000" in out
    assert "falls" in out and "of actions saturated" in out and "torque charge" in out


def test_table_one_prints_one_seed_s_cells_with_their_work_and_the_paper_s_numbers():
    out = _bench("bench/table_one.py", "docs/experiment-headtohead-2026-12-24", "--legs", "2,8")
    distance, work, speed = out.strip().split("\n\n")
    assert "| FSP w/ Dim-X | 55.1 m, 6 falls, 103 tokens (21.4) | 86.3 m, 0 falls, 100 tokens (19.9) |" in distance
    assert "| linear-dimx | 7.73M steps, 350 it, 12 min | 3.64M steps, 140 it, 12 min |" in work
    assert "| NN (baseline) | 504k steps, 535 min |" in work  # a network's work is its steps alone
    assert speed.splitlines()[0] == "| method | 2 legs | 8 legs |" and "(486.7)" in speed


def test_zoo_size_draws_figure_8_from_the_shipped_zoo(tmp_path):
    out = _bench("bench/zoo_size.py", "--out", str(tmp_path))
    assert "| fsp-dimx-legs2 | 2 | 114+92 |" in out
    assert (tmp_path / "fig8_size_distance.png").stat().st_size > 1000


def test_learning_curves_count_environment_steps(tmp_path):
    run = tmp_path / "run"
    run.mkdir()
    (run / "metrics.csv").write_text("iteration,env_steps,best_validation_distance\n1,1000,\n2,1000,3.5\n3,2000,7.25\n")
    out = _bench("bench/learning_curves.py", str(run), "-o", str(tmp_path / "c.png"), "--bar", "21.4")
    assert "4,000 environment steps, best held-out 7.25 m" in out and (tmp_path / "c.png").stat().st_size > 1000


def test_compact_zoo_refuses_a_policy_over_the_limit(tmp_path):
    r = subprocess.run([sys.executable, "bench/compact_zoo.py", "exports/fsp-dimx-legs2"], cwd=ROOT,
                       capture_output=True, text=True, timeout=600)
    assert r.returncode != 0 and "over --max-tokens 32" in r.stderr


def test_distill_linear_fits_a_linear_student_to_a_network_teacher():
    out = _bench("bench/distill_linear.py", "exports/nn-legs2/policy.json", "--rounds", "1", "--episodes", "1",
                 "--eval", "1")
    assert out.count("teacher: return ") == 1 and "round 0: " in out and "student return " in out and "falls " in out


def test_gait_profile_reads_a_clock_gait_s_cadence_and_its_legs_half_a_period_apart():
    out = _bench("bench/gait_profile.py", "exports/hand_gait_2/policy.json", "--episodes", "1")
    assert "cadence 60 steps" in out  # the hand gait's clock period
    assert "leg 1 follows leg 0 after 30 steps" in out  # phases 0 and pi: half a period
    assert out.count("%") == 6  # two legs' rows: contact and saturation per joint


BAD_INPUT = [  # (script and arguments, what its one-line error names); {tmp} is an empty folder
    (("table_one.py", "{tmp}"), "no finished cell of seed 0"),
    (("table_one.py", "docs/experiment-headtohead-2026-12-24", "--legs", "2,x"), "--legs: '2,x' is not"),
    (("learning_curves.py", "{tmp}", "-o", "{tmp}/c.png"), "no metrics.csv"),
    (("compact_zoo.py", "{tmp}"), "policy.json: no such policy file"),
    (("linear_zoo.py", "{tmp}"), "policy.json: no such policy file"),
    (("difficulty.py", "--legs", "3"), "legs must be an even number from 2 to 128, got 3"),
    (("gait_profile.py", "{tmp}/none.json"), "none.json"),
    (("stock_bipedal.py", "{tmp}"), "fsp_policy.py: not found; write it with fspgen export"),
]


def test_a_bench_script_given_bad_input_names_it_in_one_line(tmp_path):
    """The bench scripts the README names take paths and flags from a user: bad ones get ``fspgen``'s own
    one-line error (``errors.guarded``), never a traceback, and no output that looks like a result."""
    for args, cause in BAD_INPUT:
        argv = [a.replace("{tmp}", str(tmp_path)) for a in args]
        r = subprocess.run([sys.executable, f"bench/{argv[0]}", *argv[1:]], cwd=ROOT, capture_output=True,
                           text=True, timeout=120)
        assert r.returncode == 2, (args, r.stderr[-2000:])
        assert r.stderr.count("\n") == 1 and r.stderr.startswith(f"{args[0]}: error: ") and cause in r.stderr, args
        assert "|" not in r.stdout, args  # no table printed before the refusal
        assert not (tmp_path / "c.png").exists()


def test_a_zoo_entry_s_command_runs_on_a_reader_s_machine():
    """``bench/zoo.py`` writes the cell's command into the entry's README: an output folder named on the machine
    that trained it is replaced, and ``--objective`` is added only where the run's differs from today's default."""
    sys.path.insert(0, str(ROOT / "bench"))
    try:
        from zoo import reproducing_command
    finally:
        sys.path.remove(str(ROOT / "bench"))
    from fspgen.policy import Policy

    sixteen = Policy.load(ROOT / "exports/fsp-dimx-legs16/policy.json")  # a default 16-leg run: return30
    assert reproducing_command("fspgen train --legs 16 --seed 2 -o /home/x/runs/c --workers 1", sixteen, 16) == \
        "fspgen train --legs 16 --seed 2 -o runs/fsp-dimx-legs16 --workers 1"
    adopted = "fspgen train --legs 16 --seed 2 -o /x/r --workers 1  # adopted: trained apart from this grid"
    assert reproducing_command(adopted, sixteen, 16) == "fspgen train --legs 16 --seed 2 -o runs/fsp-dimx-legs16 --workers 1"
    eight = Policy.load(ROOT / "exports/fsp-dimx-legs8/policy.json")  # trained by walk, before return30
    assert reproducing_command("fspgen train --legs 8 -o runs/a", eight, 8) == \
        "fspgen train --legs 8 -o runs/a --objective walk"
