"""Training for real on a tiny budget: valid policy.json, exact resume, a cache that never changes results."""

import csv
import json

import numpy as np
import pytest

from fspgen.experiment.grid import env_steps
from fspgen.train import config_from_argv
from fspgen.train.fitting import Feedback
from fspgen.train.evaluator import EnvSpec, InlineBackend, JointEvaluator, ProcessBackend, Result, Task, run_task
from fspgen.train.fsp.trainer import FSPTrainer
from fspgen.train.objectives import FALL_COST_M, selection_score
from fspgen.train.selection import AUDIT_STREAM, CONFIRM_STREAM, SCREEN_STREAM, Finalist, HeldOut, \
    held_out_seeds, keep_finalist, pooled
from fspgen.gaits import HIP, KNEE
from fspgen.policy import Policy

# 2 legs without the 2-leg recipe's base law and course objective (TWO_LEG_RECIPE; tested on their own below)
BASE = ["--legs", "2", "--base-steps", "0", "--polish-objective", "", "--iterations", "2", "--batch-size", "8", "--episode-steps", "60", "--episodes", "1",
        "--workers", "1", "--checkpoint-every", "1", "--max-len", "12", "--validate-episodes", "1", "--confirm-episodes", "2",
        "--fit-top", "1", "--fit-steps", "1", "--fit-directions", "2", "--fit-keep", "1", "--stall-steps", "30"]
TINY = BASE + ["--polish-steps", "0"]  # search only: the iteration count alone ends the run


@pytest.mark.parametrize("method", ["fsp-dimx", "fsp"])
def test_short_training_run_writes_a_valid_policy(tmp_path, cli, method):
    out = tmp_path / "run"
    r = cli("train", "--method", method, *TINY, "-o", str(out))
    assert r.returncode == 0, r.stderr
    policy = Policy.load(out / "policy.json")
    assert policy.dimx == (method == "fsp-dimx")
    assert policy.meta["method"] == method and policy.meta["iterations"] == 2
    rows = list(csv.DictReader((out / "metrics.csv").open()))
    assert [int(r["iteration"]) for r in rows] == [1, 2]
    assert all(float(r["env_steps"]) > 0 and float(r["seconds"]) > 0 for r in rows)


def test_resume_continues_where_it_stopped(tmp_path, cli):
    a, b = tmp_path / "a", tmp_path / "b"
    assert cli("train", *TINY, "--iterations", "4", "-o", str(a)).returncode == 0
    assert cli("train", *TINY, "--iterations", "2", "-o", str(b)).returncode == 0
    r = cli("train", *TINY, "--iterations", "4", "--resume", "-o", str(b))
    assert r.returncode == 0, r.stderr
    ra = list(csv.DictReader((a / "metrics.csv").open()))
    rb = list(csv.DictReader((b / "metrics.csv").open()))
    assert [x["iteration"] for x in rb] == ["1", "2", "3", "4"]
    keys = ["best_return", "batch_mean_return", "quantile_return", "entropy", "loss"]
    assert [[x[k] for k in keys] for x in ra] == [[x[k] for k in keys] for x in rb]
    assert json.loads((a / "policy.json").read_text())["expressions"] == \
        json.loads((b / "policy.json").read_text())["expressions"]


def test_a_run_names_every_machine_it_trained_on(tmp_path, cli):
    """A run resumed on another machine (here: the same CPU with one core fewer) has minutes from both; its
    policy.json's meta.timing names both, in order, so a table of wall minutes can say whose they are."""
    import os
    import subprocess
    import sys

    from fspgen.host import machine_label

    cores = os.sched_getaffinity(0)
    if len(cores) < 2:
        pytest.skip("needs two cores to resume on a machine that differs from the first")
    out = tmp_path / "run"
    assert cli("train", *TINY, "-o", str(out)).returncode == 0
    first = json.loads((out / "policy.json").read_text())["meta"]["timing"]["machines"]
    assert first == [machine_label()]
    one = min(cores)
    r = subprocess.run([sys.executable, "-m", "fspgen.cli", "train", *TINY, "--iterations", "3", "--resume", "-o",
                        str(out)], capture_output=True, text=True, preexec_fn=lambda: os.sched_setaffinity(0, {one}))
    assert r.returncode == 0, r.stderr[-2000:]
    machines = json.loads((out / "policy.json").read_text())["meta"]["timing"]["machines"]
    assert machines == first + [machine_label().rsplit(", ", 1)[0] + ", 1 core"]


def test_existing_run_is_not_overwritten(tmp_path, cli):
    out = tmp_path / "run"
    assert cli("train", *TINY, "-o", str(out)).returncode == 0
    r = cli("train", *TINY, "-o", str(out))
    assert r.returncode == 2 and "--resume" in r.stderr


def test_cache_never_changes_a_result():
    spec = EnvSpec(legs=2)
    pols = [[HIP, KNEE], [["s5"], ["mul", "5.0", "s0"]], [HIP, KNEE], [["s5"], ["mul", "s0", "5.0"]]]
    phases = [[0.0, np.pi]] * 4
    cached = JointEvaluator(spec, (1, 2), max_steps=150)
    r1, d1 = cached.evaluate(pols, phases)
    r2, d2 = cached.evaluate(pols, phases)
    assert cached.cache_hits == 2 + 4  # the repeat and the reordered product; then all four
    steps = []
    for k, p in enumerate(pols):
        fr, fd = JointEvaluator(spec, (1, 2), max_steps=150).evaluate([p], [phases[k]])  # alone, fresh
        own = run_task(Task(tuple(map(tuple, p)), tuple(phases[k]), spec, (1, 2), 150, 0, 0.1))  # its own spelling
        assert fr[0] == r1[k] == r2[k] == own.ret and fd[0] == d1[k] == d2[k] == own.distance
        steps.append(own.steps)
    assert cached.env_steps == steps[0] + steps[1]  # only the two distinct policies were simulated
    pool = JointEvaluator(spec, (1, 2), max_steps=150, backend=ProcessBackend(2))
    try:
        rp, dp = pool.evaluate(pols, phases)
    finally:
        pool.backend.close()
    assert rp.tolist() == r1.tolist() and dp.tolist() == d1.tolist()
    assert isinstance(cached.backend, InlineBackend)


def test_bad_training_arguments(tmp_path, cli):
    for args, reason in ((["--legs", "5"], "legs"), (["--epsilon", "0"], "epsilon"), (["--phases", "gallop"], "phases"),
                         (["--fall-cost", "nan"], "fall-cost")):
        r = cli("train", *TINY, *args, "-o", str(tmp_path / "x"))
        assert r.returncode == 2 and reason in r.stderr and "Traceback" not in r.stderr


def test_best_policy_is_chosen_on_held_out_episodes(tmp_path):
    """Screened on 2 held-out seeds, confirmed on 2 more: the best's numbers are those of all 4."""
    args = config_from_argv([*TINY, "--iterations", "3", "--validate-episodes", "2", "--confirm-episodes", "2",
                             "--fit", "none", "--fall-cost", "120", "--polish-confirm-episodes", "3",
                             "--polish-objective", "", "-o", str(tmp_path)])
    trainer = FSPTrainer(args)
    rows = [trainer.search.step() for _ in range(3)]
    assert sum(r.validated for r in rows) >= 1 and rows[-1].confirmed >= 1
    screen, confirm = trainer.ctx.held_out.evaluators
    seeds = [set(trainer.search.evaluator.seeds), set(screen.seeds), set(confirm.seeds)]
    assert sum(map(len, seeds)) == len(set.union(*seeds)) == 5  # training, screen, confirmation: disjoint
    best = trainer.ctx.best
    again = JointEvaluator(screen.env, screen.seeds + confirm.seeds, max_steps=1000, stall_steps=args.stall_steps)
    ret, dist = again.evaluate([best.expressions], [best.phases])
    assert (ret[0], dist[0]) == pytest.approx((best.held_out.ret, best.held_out.distance), rel=1e-12)
    # no screened candidate beats the chosen one: not on the screen alone, nor (if confirmed) on all 4 seeds
    screened = {t.expressions: r for t, r in screen.cache.items()}
    confirmed = {t.expressions: r for t, r in confirm.cache.items()}
    for key, r in screened.items():
        if key in confirmed:
            r = pooled(r, 2, confirmed[key], 2)
        assert selection_score([r], args.objective)[0] <= best.held_out.score + 1e-9
    d, f = best.held_out.distance, best.held_out.falls
    assert best.held_out.score == pytest.approx(d - (d + FALL_COST_M) * f)  # the search's fall cost picked it
    saved = Policy.load(tmp_path / "policy.json")
    assert saved.meta["validation_falls"] == f
    trainer.polish.begin(trainer.search.contenders)  # from now on a fall costs --fall-cost, the best re-scored
    held = trainer.ctx.held_out
    assert held.fall_cost == 120.0 and len(held.confirmer.seeds) == 3
    assert held.confirmer.seeds[:2] == confirm.seeds  # the search's confirmation seeds come first
    assert trainer.ctx.best.held_out.score == pytest.approx(d - (d + 120.0) * f)
    assert saved.meta["validation_return"] == best.held_out.ret and saved.meta["validation_episodes"] == 4


def test_fitted_policy_is_what_was_scored(tmp_path):
    """A fitted policy's held-out score is reproduced by simulating its policy.json tokens from scratch."""
    args = config_from_argv([*TINY, "--iterations", "2", "--validate-episodes", "2", "--confirm-episodes", "0",
                             "-o", str(tmp_path)])
    trainer = FSPTrainer(args)
    rows = [trainer.search.step() for _ in range(2)]
    assert all(r.fitted == 1 for r in rows)  # --fit-top 1: one new structure per iteration
    assert len(trainer.search.fitted) == 2
    best = trainer.ctx.best
    screen = trainer.ctx.held_out.screen
    again = JointEvaluator(screen.env, screen.seeds, max_steps=1000, stall_steps=args.stall_steps)
    ret, dist = again.evaluate([best.expressions], [best.phases])
    assert (ret[0], dist[0]) == (best.held_out.ret, best.held_out.distance)
    if best.fit is not None:  # the fit's template with its parameters is the stored policy, token for token
        from fspgen.train.fitting import instantiate

        assert instantiate(best.fit["template"], np.array(best.fit["theta"])) == best.expressions


def test_work_budget_search_then_polish_then_audit(tmp_path, cli):
    """--iterations ends the search, --polish-steps ARS steps run on the best structure (with feedback terms
    added), the audit closes; the summary names time-to-walk; the clock's facts are in meta.timing alone."""
    out = tmp_path / "run"
    r = cli("train", *BASE, "--polish-steps", "3", "--polish-feedback", "s1,s2", "--validate-every", "1",
            "--polish-confirm-episodes", "1", "--audit-episodes", "1", "-o", str(out))
    assert r.returncode == 0, r.stderr
    rows = list(csv.DictReader((out / "metrics.csv").open()))
    assert [x["phase"] for x in rows][:5] == ["search"] * 2 + ["polish"] * 3 and len(rows) <= 6
    walls = [float(x["wall_seconds"]) for x in rows]
    assert walls == sorted(walls)
    assert "polish done (3 steps)" in r.stdout and "cut by" not in r.stdout
    walked = "time-to-walk" in r.stdout
    assert walked or "never reached 21.4 m" in r.stdout
    meta = Policy.load(out / "policy.json").meta
    assert meta["phase"] == "polish" and meta["polish_steps"] == 3 and meta["env_steps"] > 0
    assert meta["timing"]["wall_seconds"] > 0 and meta["timing"]["cut"] is None
    assert (meta["walked_at_env_steps"] is not None) == walked
    assert not {"wall_seconds", "time_to_walk_seconds"} & set(meta)
    import torch

    state = torch.load(out / "checkpoint.pt", weights_only=True)
    (polish,) = state["polish"]["runs"]
    for expr in polish["fitter"]["template"]:  # add, add, add, <expression>, b, mul, w1, s1, mul, w2, s2
        assert expr[:3] == ["add"] * 3 and expr[-6::3] == ["mul", "mul"] and expr[-4::3] == ["s1", "s2"]
    assert len(polish["feedback"]["biases"]) == 2 and polish["feedback"]["inputs"] == [1, 2]
    assert state["polish"]["moments"]["count"] > 0  # the feedback is searched on normalised inputs


def test_a_time_budget_is_a_cap_that_says_it_cut_the_run(tmp_path, cli):
    """A run of 1000 iterations under a 0.05-minute cap: no iteration starts that the last one's duration says
    would end past the cap (it is honoured within one iteration), and the summary and meta.timing say where."""
    out = tmp_path / "run"
    r = cli("train", *TINY, "--iterations", "1000", "--time-budget", "0.05", "-o", str(out))
    assert r.returncode == 0, r.stderr
    rows = list(csv.DictReader((out / "metrics.csv").open()))
    ends, took = [float(x["wall_seconds"]) for x in rows], [float(x["seconds"]) for x in rows]
    assert all(end - t + before <= 0.05 * 60 for end, t, before in zip(ends[1:], took[1:], took))  # forecast held
    assert ends[-1] + took[-1] > 0.05 * 60  # it stopped because the next would have crossed
    cut = f"cut by the time budget of 0.05 min after {len(rows)} of 1000 search iterations"
    assert cut in r.stdout
    meta = Policy.load(out / "policy.json").meta
    assert meta["timing"]["cut"] == cut and meta["iterations"] == len(rows) < 1000


AUDITED = [*BASE, "--seed", "1", "--polish-steps", "3",
           "--validate-every", "1", "--polish-confirm-episodes", "2", "--audit-episodes", "3"]


def test_polish_ends_with_an_audit_on_fresh_terrains(tmp_path, cli):
    """The polish's best confirmed candidates run on terrains no choice has seen; the pick is the best over
    all its held-out episodes (screen, confirmation, audit), and policy.json says so, reproducibly."""
    out = tmp_path / "run"
    r = cli("train", *AUDITED, "-o", str(out))
    assert r.returncode == 0, r.stderr
    assert "audit of" in r.stdout and "fresh episodes" in r.stdout
    [summary] = [line for line in r.stdout.splitlines() if line.startswith("audit: ")]
    assert "; falls " in summary  # each finalist's held-out falls beside its score: the score may price a fall low
    rows = list(csv.DictReader((out / "metrics.csv").open()))
    assert [x["phase"] for x in rows][-1] == "audit"
    policy = Policy.load(out / "policy.json")
    audit = policy.meta["audit"]
    assert audit["episodes"] == 3 and 1 <= audit["finalists"] <= 4 == len(audit["scores_before"]) + 4 - audit["finalists"]
    k = audit["chosen"]
    assert audit["scores_after"][k] == max(audit["scores_after"]) and audit["float32_refused"] == []
    screen, confirm, fresh = (held_out_seeds(1, stream, n) for stream, n in
                              ((SCREEN_STREAM, 1), (CONFIRM_STREAM, 2), (AUDIT_STREAM, 3)))
    assert not set(fresh) & (set(screen) | set(confirm))
    again = JointEvaluator(EnvSpec(2, policy.period, policy.torque_cost, policy.reads_side), screen + confirm + fresh,
                           max_steps=1000, stall_steps=30)
    [res] = again.results([policy.expressions], [list(policy.phases)])
    assert policy.meta["validation_episodes"] == 6
    assert (res.distance, res.falls) == pytest.approx((policy.meta["validation_distance"],
                                                       policy.meta["validation_falls"]), rel=1e-9, abs=1e-12)
    assert selection_score([res], "walk", 200.0)[0] == pytest.approx(audit["scores_after"][k], abs=1e-3)
    r = cli("train", *AUDITED, "--resume", "-o", str(out))  # nothing new to judge: no second audit
    assert r.returncode == 0 and "audited" in r.stdout, r.stdout
    assert len(list(csv.DictReader((out / "metrics.csv").open()))) == len(rows)
    # a longer polish is audited again, on the stream's next terrains, against the pick (its record kept)
    r = cli("train", *AUDITED, "--polish-steps", "5", "--resume", "-o", str(out))
    assert r.returncode == 0, r.stderr
    more = list(csv.DictReader((out / "metrics.csv").open()))
    assert [x["phase"] for x in more[len(rows):]] == ["polish", "polish", "audit"]
    second = Policy.load(out / "policy.json").meta
    assert second["audit"]["first_seed"] == 3 and second["audit"]["episodes"] == 3
    assert second["validation_episodes"] in (6, 9)  # a new candidate's 3 + 3, or the first pick's 6 + 3


def test_the_audit_unseats_a_lucky_record():
    """A finalist whose record came from luck (here: a policy that does nothing, credited with 60 m) loses
    to the 2-leg zoo gait on the audit's fresh terrains, though its record scored higher."""
    from pathlib import Path

    gait = Policy.load(Path(__file__).parent.parent / "exports" / "fsp-dimx-legs2" / "policy.json")
    held = HeldOut(EnvSpec(2, gait.period, gait.torque_cost, gait.reads_side), seed=0, episodes=1, confirm=0, stall_steps=0,
                   kind="walk", fall_cost=200.0)
    walker = JointEvaluator(held.screen.env, (123,), max_steps=1000, stall_steps=0).results(
        [gait.expressions], [list(gait.phases)])[0]
    lucky = Finalist([["0.0"], ["0.0"]], list(gait.phases), 60.0, Result(0.0, 60.0, 0, 0.0), 1, {})
    honest = Finalist(gait.expressions, list(gait.phases), float(selection_score([walker], "walk", 200.0)[0]),
                      walker, 1, {})
    assert lucky.score > honest.score
    (s_lucky, r_lucky, n), (s_honest, _, _) = held.audit([lucky, honest], 4)
    assert n == 5 and r_lucky.distance < 20.0  # pooled with 4 fresh episodes in which it does not walk
    assert s_honest > s_lucky


def test_the_audit_passes_over_a_finalist_the_c_export_would_refuse():
    """The pick is a controller ``export --lang c`` writes: a finalist whose float32 form acts otherwise than the
    policy on the states it reaches loses to the next best by score, with the export's own check; when none
    exports, the best by score is kept (and the export says why)."""
    from pathlib import Path

    from fspgen.export import float32_refusal
    from fspgen.train.fsp.audit import pick

    gait = Policy.load(Path(__file__).parent.parent / "exports" / "fsp-dimx-legs2" / "policy.json")
    ill = Policy(legs=2, expressions=[["sin", "mul", "10000000.0", "s2"], gait.expressions[1]], phases=gait.phases,
                 period=gait.period, torque_cost=gait.torque_cost)  # sin of 1e7 times the hull's angular speed
    assert float32_refusal(gait) is None
    assert "too ill-conditioned for float32" in float32_refusal(ill)
    k, refused = pick([5.0, 4.0, 4.0], lambda i: float32_refusal([ill, gait, gait][i]))
    assert k == 1 and list(refused) == [0]
    assert pick([1.0, 2.0], lambda i: "refused") == (1, {1: "refused", 0: "refused"})


def test_finalists_keep_the_best_few_distinct():
    def f(name, score):
        return Finalist([[name]], None, score, Result(0.0, score, 0), 8)

    key = lambda x: x.expressions[0][0]  # noqa: E731
    kept: list = []
    for entry in [f("a", 1.0), f("b", 3.0), f("a", 2.0), f("c", 0.5), f("b", 2.5), f("d", 4.0)]:
        kept = keep_finalist(kept, entry, 3, key)
    assert [(key(x), x.score) for x in kept] == [("d", 4.0), ("b", 3.0), ("a", 2.0)]
    assert Finalist.from_state(json.loads(json.dumps(kept[0].state()))) == kept[0]


def test_target_distance_stops_the_run(tmp_path, cli):
    out = tmp_path / "run"
    r = cli("train", *TINY, "--iterations", "50", "--target-distance", "-1000", "-o", str(out))
    assert r.returncode == 0, r.stderr
    assert "reached --target-distance" in r.stdout
    assert len(list(csv.DictReader((out / "metrics.csv").open()))) == 1


def test_sigterm_checkpoints_and_resumes(tmp_path):
    """SIGTERM (what schedulers send) ends the run like Ctrl-C: checkpoint, policy kept, resumable."""
    import signal
    import subprocess
    import sys

    out = tmp_path / "run"
    from conftest import wait_running

    proc = subprocess.Popen([sys.executable, "-m", "fspgen.cli", "train", *TINY, "--iterations", "1000",
                             "-o", str(out)], stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    wait_running(out, proc, rows=1)
    proc.send_signal(signal.SIGTERM)
    stdout, _ = proc.communicate(timeout=120)
    assert proc.returncode == 130, stdout[-1500:]
    assert "terminated" in stdout and "--resume" in stdout
    done = len(list(csv.DictReader((out / "metrics.csv").open())))
    assert (out / "checkpoint.pt").exists() and Policy.load(out / "policy.json")
    r = subprocess.run([sys.executable, "-m", "fspgen.cli", "train", "--resume", "-o", str(out),
                        "--iterations", str(done + 1)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert len(list(csv.DictReader((out / "metrics.csv").open()))) == done + 1


def test_a_stop_swallowed_by_a_finaliser_still_stops_the_run():
    """A signal handler can run inside a ``__del__``, where its exception is dropped: the request is kept."""
    import os
    import signal

    from fspgen.train.base import _Stop, _StopRequest

    before = signal.getsignal(signal.SIGTERM)
    with _StopRequest() as request:
        try:
            os.kill(os.getpid(), signal.SIGTERM)
        except BaseException:  # noqa: BLE001 (what a finaliser does with it)
            pass
        with pytest.raises(_Stop):
            request.check()
    assert signal.getsignal(signal.SIGTERM) is before


def test_steady_objective_charges_the_hull_pitch():
    """``steady`` = ``walk`` × (1 - PITCH_WEIGHT × the mean squared hull pitch over the rows the policy read)."""
    from fspgen.rollout import rollout
    from fspgen.train.objectives import PITCH_INPUT, PITCH_WEIGHT, mean_square, objective

    ev = JointEvaluator(EnvSpec(legs=2), (3,), max_steps=80, stall_steps=0, moments=True)
    [res] = ev.results([[HIP, KNEE]], [[0.0, np.pi]])
    policy = Policy(legs=2, expressions=[HIP, KNEE], phases=[0.0, np.pi])
    ep = rollout(policy.make_env(), policy.act, seed=3, steps=80, record=True)
    pitch2 = float(np.mean([o[1] ** 2 for o in ep.observations]))  # obs[1]: the hull's angle, every leg's s1
    assert pitch2 > 0 and mean_square(res, PITCH_INPUT) == pytest.approx(pitch2, rel=1e-6)
    assert objective([res], "steady")[0] == pytest.approx(objective([res], "walk")[0] * (1 - PITCH_WEIGHT * pitch2))
    with pytest.raises(ValueError, match="moments"):
        objective([Result(0.0, 1.0, 10)], "steady")


def test_course_objective_projects_the_benchmark_score_from_shorter_episodes():
    """``course`` scores an episode as BipedalWalker-v3 would over its whole course: the shipped 2-leg controller's
    first 1000 steps project the return its 1600-step episode on the same terrain ends with (it finishes), and
    the projection charges torque per metre: of two gaits with one charge per metre, the faster scores no more."""
    from fspgen.train.objectives import COURSE_M, COURSE_STEPS, PROGRESS_PER_M, course_return, objective

    policy = Policy.load("exports/fsp-dimx-legs2/policy.json")
    spec = EnvSpec(legs=2, side=policy.reads_side)
    short, = JointEvaluator(spec, (11,), max_steps=1000, stall_steps=0).results([policy.expressions], [policy.phases])
    whole, = JointEvaluator(spec, (11,), max_steps=COURSE_STEPS, stall_steps=0).results([policy.expressions],
                                                                                       [policy.phases])
    assert whole.falls == 0 and whole.steps < COURSE_STEPS and whole.distance >= COURSE_M  # it finished
    assert objective([short], "course")[0] == pytest.approx(whole.ret, abs=4.0)
    assert objective([short], "course")[0] > short.ret + 80  # the 1000-step return misses the rest of the course
    # charge per metre 0.7: a gait at 0.06 m a step and one at 0.08 finish alike, and the faster one pays no less
    slow, fast = (Result(PROGRESS_PER_M * d - 0.7 * d, d, 1000) for d in (60.0, 80.0))
    assert course_return(slow) == pytest.approx(course_return(fast)) == pytest.approx((PROGRESS_PER_M - 0.7) * COURSE_M)
    crawl = Result(PROGRESS_PER_M * 20 - 10, 20.0, 1000)  # 32 m in 1600 steps: does not finish
    assert course_return(crawl) == pytest.approx((PROGRESS_PER_M * 0.02 - 0.01) * COURSE_STEPS)
    assert course_return(Result(-90.0, 3.0, 200, 1.0)) == -90.0  # every episode fell: its own return
    assert course_return(Result(130.0, 40.0, 2000, 0.0, (), 2)) == course_return(Result(130.0, 40.0, 1000))


def test_start_from_polishes_a_given_policy_under_its_own_objective(tmp_path, cli):
    """--start-from skips the search: the given policy is judged on the held-out seeds and is the best the
    polish starts from; --polish-objective return picks by the env's return (torque charged), in the polish
    and the audit alike; a policy of another leg count is refused in one line."""
    out = tmp_path / "run"
    gait = "exports/hand_gait_2/policy.json"
    r = cli("train", *BASE, "--start-from", gait, "--polish-objective", "return", "--polish-steps", "2",
            "--polish-feedback", "", "--validate-every", "1", "--polish-confirm-episodes", "1",
            "--audit-episodes", "1", "-o", str(out))
    assert r.returncode == 0, r.stderr
    rows = list(csv.DictReader((out / "metrics.csv").open()))
    assert {x["phase"] for x in rows} <= {"polish", "audit"} and "0 search iterations, 2 polish steps" in r.stdout
    policy = Policy.load(out / "policy.json")
    assert policy.meta["phase_pattern"] == "given" and policy.phases == Policy.load(gait).phases
    best = float(rows[-1]["best_validation_score"])
    assert best == pytest.approx(float(rows[-1]["best_validation_return"]))  # the score is the return
    r = cli("train", *BASE, "--start-from", "exports/hand_gait_8/policy.json", "-o", str(tmp_path / "other"))
    assert r.returncode == 2 and "a Dim-X policy for 8 legs; this run trains 2 legs" in r.stderr, r.stderr
    assert not (tmp_path / "other").exists()  # refused before any file is written


def test_a_compact_run_on_a_base_law_stores_only_what_fits(tmp_path, cli):
    """A search on a base law judges sample + law (the law's 21 terms a joint: far over --max-tokens). Such a best
    is never written to policy.json nor audited: the first pruned iterate the polish validates replaces it, and a
    run that ends before one is validated says so instead of storing an oversized policy. A compact run trains
    no base law of its recipe's (the 2- and 4-leg defaults)."""
    def resolved(*argv: str):
        return config_from_argv([*argv, "-o", "x"]).resolved()

    assert resolved("--legs", "4", "--max-tokens", "32").base_steps == 0
    assert resolved("--legs", "2", "--max-tokens", "32").base_steps == 0
    assert resolved("--legs", "4", "--max-tokens", "32", "--base-steps", "10").base_steps == 10  # a flag given wins
    law = tmp_path / "law"
    r = cli("train", "--method", "linear-dimx", "--legs", "2", "--ars-steps", "2", "--ars-directions", "2",
            "--ars-keep", "1", "--validate-episodes", "1", "--confirm-episodes", "2", "--workers", "1",
            "--stall-steps", "30", "-o", str(law))
    assert r.returncode == 0, r.stderr
    args = [*BASE, "--fit-top", "0", "--base", str(law / "policy.json"), "--max-tokens", "24", "--validate-every", "1",
            "--polish-confirm-episodes", "1", "--audit-episodes", "1"]
    out = tmp_path / "run"
    r = cli("train", *args, "--polish-steps", "2", "-o", str(out))
    assert r.returncode == 0, r.stderr
    policy = Policy.load(out / "policy.json")
    assert max(len(e) for e in policy.expressions) <= 24
    assert policy.meta["tokens"] == [len(e) for e in policy.expressions] and policy.meta["polish_steps"] == 2
    search_only = tmp_path / "search-only"
    r = cli("train", *args, "--polish-steps", "0", "-o", str(search_only))
    assert r.returncode == 2 and "no policy within --max-tokens 24 was validated" in r.stderr
    assert r.stderr.strip().splitlines()[-1].startswith("fspgen train: error: no policy within --max-tokens 24")
    assert "Traceback" not in r.stderr and not (search_only / "policy.json").exists()
    r = cli("train", "--resume", "--polish-steps", "2", "-o", str(search_only))  # as the error says
    assert r.returncode == 0, r.stderr
    assert max(len(e) for e in Policy.load(search_only / "policy.json").expressions) <= 24


def test_max_tokens_keeps_every_stored_expression_within_the_limit(tmp_path, cli):
    """--max-tokens 24: the search samples at most 20 tokens, the polish prunes its 20-term feedback law halfway
    to the terms that fit, and nothing longer is ever kept: policy.json, its finalists and the checkpoint's fit."""
    import torch

    from fspgen.train.fsp import compact

    out = tmp_path / "run"
    r = cli("train", *BASE, "--max-tokens", "24", "--polish-steps", "4", "--validate-every", "1",
            "--polish-confirm-episodes", "1", "--audit-episodes", "1", "-o", str(out))
    assert r.returncode == 0, r.stderr
    policy = Policy.load(out / "policy.json")
    assert max(len(e) for e in policy.expressions) <= 24 and policy.meta["tokens"] == [len(e) for e in policy.expressions]
    state = torch.load(out / "checkpoint.pt", weights_only=True)
    (run,) = state["polish"]["runs"]
    assert run["pruned"] and all(len(e) <= 24 for e in run["fitter"]["template"])
    kept = Feedback.from_state(run["feedback"])
    assert 0 < len(kept.inputs) < 20 and all(len(e) <= 24 for f in state["polish"]["finalists"] for e in f["expressions"])
    # the pruning keeps the largest normalised weights
    tpl, theta = compact.template([["sin", "s0"], ["s5"]], 24)
    from fspgen.train.fitting import with_feedback

    tpl, theta, fb = with_feedback(tpl, theta, [f"s{i}" for i in range(20)])
    theta[[w[7] for w in fb.weights]] = 3.0   # s7 matters most, then s2
    theta[fb.weights[1][2]] = -2.0
    pruned, kept, idle = compact.prune(tpl, theta, fb, 24)
    assert kept.inputs[:2] == (2, 7) or set(kept.inputs) >= {2, 7}
    assert all(len(e) <= 24 for e in pruned) and len(idle) == 2 * (20 - len(kept.inputs))
    r = cli("train", *BASE, "--max-tokens", "5", "-o", str(tmp_path / "x"))
    assert r.returncode == 2 and "--max-tokens 5: leaves no room" in r.stderr
    rows = [r for r in csv.DictReader((out / "metrics.csv").open()) if r["phase"] == "polish"]
    early = tmp_path / "early"  # pruned after the first of 4 steps: every step from then on can be the policy
    r = cli("train", *BASE, "--max-tokens", "24", "--prune-at", "0.25", "--polish-steps", "4", "--validate-every",
            "1", "--polish-confirm-episodes", "1", "--audit-episodes", "1", "-o", str(early))
    assert r.returncode == 0, r.stderr
    early_rows = [r for r in csv.DictReader((early / "metrics.csv").open()) if r["phase"] == "polish"]
    assert [r["validated"] for r in rows] == ["0", "1", "1", "1"]
    assert [r["validated"] for r in early_rows] == ["1", "1", "1", "1"]
    r = cli("train", *BASE, "--prune-at", "0.25", "-o", str(tmp_path / "x"))
    assert r.returncode == 2 and "--prune-at prunes a compact polish" in r.stderr
    r = cli("train", *BASE, "--max-tokens", "24", "--prune-at", "1", "-o", str(tmp_path / "x"))
    assert r.returncode == 2 and "--prune-at must be between 0 and 1" in r.stderr


def _one_polish_step(tmp_path, cli, *flags: str) -> tuple[dict, np.ndarray, Feedback]:
    """One polish step from the 2-leg hand gait with a feedback law on s1, s2: the checkpoint's fitter, the
    start's parameters and where its law sits."""
    from fspgen.reading import read_torch_checkpoint
    from fspgen.train.fitting import parametrize, with_feedback

    out, gait = tmp_path / "run", "exports/hand_gait_2/policy.json"
    r = cli("train", *BASE, "--start-from", gait, "--polish-steps", "1", *flags, "--polish-feedback", "s1,s2",
            "--validate-every", "1", "--polish-confirm-episodes", "1", "--audit-finalists", "0", "-o", str(out))
    assert r.returncode == 0, r.stderr
    fitter = read_torch_checkpoint(out / "checkpoint.pt", "FSP")["polish"]["runs"][0]["fitter"]
    template, theta, feedback = with_feedback(*parametrize(Policy.load(gait).expressions), ("s1", "s2"))
    assert fitter["template"] == template
    return fitter, theta, feedback


def test_fit_scale_effect_caps_the_noise_of_the_numbers_that_move_the_action_most(tmp_path, cli):
    """``--fit-scale effect``: the polish measures, on a rollout of the policy it starts from, how far each of
    the structure's numbers moves the action per unit of noise, and cuts the scale of those past a feedback
    weight's (FEEDBACK_SCALE); the feedback law's scales and every smaller one stay as ``magnitude`` sets them."""
    from fspgen.train.fsp.config import FEEDBACK_SCALE

    fitter, theta, feedback = _one_polish_step(tmp_path, cli, "--fit-scale", "effect")
    magnitude = np.maximum(1.0, np.abs(theta))
    magnitude[feedback.slots()] = FEEDBACK_SCALE
    scale = np.array(fitter["scale"])
    own = np.setdiff1d(np.arange(theta.size), feedback.slots())
    assert np.all(scale <= magnitude + 1e-12) and np.array_equal(scale[feedback.slots()], magnitude[feedback.slots()])
    assert np.any(scale[own] < 0.9 * magnitude[own])  # the hand gait's clock gains move its hips past the cap


def test_feedback_scale_sets_the_units_the_polish_moves_its_feedback_law_in(tmp_path, cli):
    """``--feedback-scale``: the feedback law's weights get that scale (1: the linear trainer's units, in which
    --fit-step-size 0.02 --fit-noise 0.03 are linear-dimx's ARS), the structure's numbers keep max(1, |value|);
    a scale that is not a positive number is refused in one line."""
    fitter, theta, feedback = _one_polish_step(tmp_path, cli, "--feedback-scale", "1")
    scale = np.array(fitter["scale"])
    own = np.setdiff1d(np.arange(theta.size), feedback.slots())
    assert np.all(scale[feedback.slots()] == 1.0)
    assert np.array_equal(scale[own], np.maximum(1.0, np.abs(theta[own])))
    for bad in ("0", "-1", "nan"):
        r = cli("train", *BASE, "--feedback-scale", bad, "-o", str(tmp_path / "x"))
        assert r.returncode == 2 and "--feedback-scale must be a positive number" in r.stderr
        assert len(r.stderr.strip().splitlines()) == 1


def test_two_legs_with_dim_x_default_to_the_benchmark_recipe():
    """``fspgen train --legs 2`` is TWO_LEG_RECIPE (side, a 350-step base law, the course objective in the polish, and
    on a base the law's own ARS settings in the polish: BASE_POLISH); every part is still a flag, a run with its own
    start trains no base, and nothing else changes."""
    from fspgen.train.fsp.config import BASE_POLISH, FEEDBACK_SCALE, TWO_LEG_RECIPE
    from fspgen.train.linear.config import LinearConfig

    def resolved(*argv: str):
        return config_from_argv([*argv, "-o", "x"]).resolved()

    two = resolved("--legs", "2")
    assert {k: getattr(two, k) for k in TWO_LEG_RECIPE} == TWO_LEG_RECIPE == \
        {"side": True, "base_steps": 350, "polish_objective": "course", "fit_objective": "course"}
    law = LinearConfig()  # on its base law the polish goes on with the law's own ARS settings
    assert {k: getattr(two, k) for k in BASE_POLISH} == {"fit_directions": law.ars_directions, "fit_keep": law.ars_keep,
                                                         "fit_step_size": law.ars_step_size, "fit_noise": law.ars_noise,
                                                         "fit_episodes": law.ars_episodes, "feedback_scale": 1.0}
    coarse = {"fit_directions": 8, "fit_keep": 4, "fit_step_size": 0.05, "fit_noise": 0.05, "fit_episodes": 2,
              "feedback_scale": FEEDBACK_SCALE}
    no_base = resolved("--legs", "2", "--base-steps", "0")
    assert {k: getattr(no_base, k) for k in coarse} == coarse and no_base.polish_objective == "course"
    assert resolved("--legs", "2", "--base", "x.json").fit_noise == law.ars_noise
    plain = {"side": False, "base_steps": 0, "objective": "walk", "polish_objective": "", "fit_objective": "steady",
             "fit_noise": 0.05, "feedback_scale": FEEDBACK_SCALE}
    for argv in (["--legs", "6"], ["--legs", "2", "--method", "fsp"], ["--legs", "2", "--method", "dsp-dimx"]):
        c = resolved(*argv)
        assert {k: getattr(c, k) for k in plain} == plain, argv
    assert resolved("--legs", "2", "--base", "exports/fsp-dimx-legs2/policy.json").base_steps == 0
    assert resolved("--legs", "2", "--fit", "none").base_steps == 0
    assert resolved("--legs", "2", "--no-side").side is False and resolved("--legs", "4", "--side").side is True
    assert resolved("--legs", "2", "--polish-objective", "", "--fit-objective", "steady").polish_objective == ""
    assert resolved("--legs", "2", "--method", "linear-dimx").side is False


def test_four_legs_with_dim_x_default_to_a_law_first_recipe_at_the_baselines_work():
    """``fspgen train --legs 4`` is FOUR_LEG_RECIPE: a 100-step side law, 10 search iterations on it and a 35-step
    polish with the law's own ARS (LAW_FIRST_BUDGETS, BASE_POLISH). A run that trains no law of its own keeps
    FSP_BUDGETS' search from nothing; FSP without Dim-X and ``--budget demo`` (make demo) are what they were."""
    from fspgen.train.fsp.config import BASE_POLISH, FEEDBACK_SCALE, FSP_BUDGETS, FOUR_LEG_RECIPE, LAW_FIRST_BUDGETS

    def resolved(*argv: str):
        return config_from_argv([*argv, "-o", "x"]).resolved()

    four = resolved("--legs", "4")
    assert {k: getattr(four, k) for k in FOUR_LEG_RECIPE} == FOUR_LEG_RECIPE == {"side": True, "base_steps": 100}
    assert (four.iterations, four.polish_steps, four.audit_episodes) == tuple(LAW_FIRST_BUDGETS[4]) == (10, 35, 64)
    assert {k: getattr(four, k) for k in BASE_POLISH} == BASE_POLISH
    assert (four.objective, four.polish_objective, four.fit_objective) == ("walk", "", "steady")
    assert resolved("--legs", "4", "--iterations", "20").polish_steps == 70  # the polish scales with its own budget
    scratch = FSP_BUDGETS[4]
    for argv in (["--base-steps", "0"], ["--fit", "none"], ["--start-from", "x.json"]):
        c = resolved("--legs", "4", *argv)
        assert (c.base_steps, c.iterations, c.polish_steps) == (0, scratch.iterations, scratch.polish_steps), argv
        assert (c.fit_directions, c.feedback_scale) == (8, FEEDBACK_SCALE), argv
    given = resolved("--legs", "4", "--base", "x.json")  # a law given: searched on as before, polished as the law
    assert (given.base_steps, given.iterations, given.fit_directions, given.feedback_scale) == (0, 65, 16, 1.0)
    fsp = resolved("--legs", "4", "--method", "fsp")
    assert (fsp.side, fsp.base_steps, fsp.iterations, fsp.fit_directions) == (False, 0, 65, 8)
    demo = resolved("--legs", "4", "--budget", "demo")
    assert (demo.side, demo.base_steps, demo.iterations, demo.polish_steps, demo.fit_directions) == (False, 0, 21, 34, 8)
    assert resolved("--legs", "4", "--no-side").side is False


def test_dim_x_from_8_to_16_legs_defaults_to_a_torque_charged_search():
    """DIMX_RECIPE: from 8 to 16 legs FSP w/ Dim-X's search maximises return30 and its polish picks by distance
    (walk); 4 and 32 legs, FSP without Dim-X and DSP keep walk, a flag wins, and the work budget is FSP_BUDGETS'."""
    from fspgen.train.fsp.config import DIMX_RECIPE, FSP_BUDGETS

    def resolved(*argv: str):
        return config_from_argv([*argv, "-o", "x"]).resolved()

    for legs in (8, 12, 16):
        c = resolved("--legs", str(legs))
        assert (c.objective, c.polish_objective) == (DIMX_RECIPE["objective"], DIMX_RECIPE["polish_objective"]) \
            == ("return30", "walk"), legs
        assert not c.side and c.base_steps == 0 and c.fit_objective == "steady"  # the rest as before
    for argv in (["--legs", "4"], ["--legs", "6"], ["--legs", "32"], ["--legs", "8", "--method", "fsp"],
                 ["--legs", "8", "--method", "dsp-dimx"]):
        c = resolved(*argv)
        assert (c.objective, c.polish_objective) == ("walk", ""), argv
    assert resolved("--legs", "8", "--objective", "walk").objective == "walk"
    assert resolved("--legs", "8", "--polish-objective", "").polish_objective == ""
    eight = resolved("--legs", "8")
    assert (eight.iterations, eight.polish_steps) == FSP_BUDGETS[8][:2] == (50, 108)
    on_law = resolved("--legs", "8", "--base", "x.json")  # BASE_POLISH is the 2-leg recipe's, not this one's
    assert (on_law.fit_directions, on_law.fit_noise, on_law.feedback_scale, on_law.objective) == (8, 0.05, 0.6, "return30")


def test_base_steps_trains_the_base_law_first_in_the_same_command(tmp_path, cli):
    """--base-steps N: the linear law of N ARS steps is trained into RUN/base (the very run --method linear-dimx
    would give with the run's seed, walker, side and judge), the search goes on top of it, and a resumed run
    keeps the law and does not train it again; with --base or --start-from it is refused in one line."""
    out = tmp_path / "run"
    args = [*BASE, "--fit-top", "0", "--side", "--base-steps", "2", "--polish-steps", "1", "--validate-every", "1",
            "--polish-confirm-episodes", "1", "--audit-finalists", "0"]
    r = cli("train", *args, "-o", str(out))
    assert r.returncode == 0, r.stderr
    assert (out / "base" / "done").exists() and "training the base law: linear-dimx, 2 ARS steps" in r.stdout
    alone = tmp_path / "alone"
    r = cli("train", "--method", "linear-dimx", "--legs", "2", "--side", "--ars-steps", "2", "--validate-episodes",
            "1", "--confirm-episodes", "2", "--workers", "1", "--stall-steps", "30", "-o", str(alone))
    assert r.returncode == 0, r.stderr
    law = Policy.load(out / "base" / "policy.json")
    assert law.reads_side and law.expressions == Policy.load(alone / "policy.json").expressions
    rows = list(csv.DictReader((out / "metrics.csv").open()))
    assert [x["phase"] for x in rows] == ["search", "search", "polish"]
    assert all(float(x["best_validation_score"]) >= float(rows[0]["best_validation_score"]) for x in rows)
    base_rows = list(csv.DictReader((out / "base" / "metrics.csv").open()))

    def steps(rs):
        return sum(int(float(x["env_steps"])) for x in rs)

    # the command's work is the base law's and the search's: its meta, its rows' wall clock and the experiment's count
    base_wall = float(base_rows[-1]["wall_seconds"])
    meta = Policy.load(out / "policy.json").meta
    assert meta["env_steps"] == steps(base_rows) + steps(rows) == env_steps(out) and steps(base_rows) > 0
    assert float(rows[0]["wall_seconds"]) > base_wall and meta["timing"]["wall_seconds"] >= round(base_wall, 1)
    r = cli("train", "--resume", "--polish-steps", "2", "-o", str(out))
    assert r.returncode == 0 and "training the base law" not in r.stdout, r.stderr
    rows = list(csv.DictReader((out / "metrics.csv").open()))
    assert len(rows) == 4 and Policy.load(out / "policy.json").meta["env_steps"] == steps(base_rows) + steps(rows)
    r = cli("train", *args, "--base", str(alone / "policy.json"), "-o", str(tmp_path / "both"))
    assert r.returncode == 2 and "--base-steps trains the run's base law itself" in r.stderr


def test_base_searches_on_top_of_a_linear_law_and_polishes_it_on(tmp_path, cli):
    """--base LAW: the law alone is judged first and is the best a sample must beat, every sample is evaluated on
    top of it, and the polish starts from the best with the law as its feedback law (unfolded with moments measured
    on the best's rollouts), so its first candidates are that policy plus noise; a resumed run keeps the law it
    began on, and a law that is not linear, or a run that skips the search, is refused in one line."""
    from fspgen.symbolic.evaluate import compile_program
    from fspgen.symbolic.program import Program
    from fspgen.train.fsp.base_law import BaseLaw
    from fspgen.train.fsp.config import FSPConfig

    law = tmp_path / "law"
    r = cli("train", "--method", "linear-dimx", "--legs", "2", "--ars-steps", "2", "--ars-directions", "2",
            "--ars-keep", "1", "--validate-episodes", "1", "--confirm-episodes", "2", "--workers", "1",
            "--stall-steps", "30", "-o", str(law))
    assert r.returncode == 0, r.stderr
    base = Policy.load(law / "policy.json")
    out = tmp_path / "run"
    args = [*BASE, "--fit-top", "0", "--base", str(law / "policy.json"), "--polish-steps", "1", "--validate-every",
            "1", "--polish-confirm-episodes", "1", "--audit-finalists", "0"]
    r = cli("train", *args, "-o", str(out))
    assert r.returncode == 0, r.stderr
    rows = list(csv.DictReader((out / "metrics.csv").open()))
    assert [x["phase"] for x in rows] == ["search", "search", "polish"]
    judged = float(rows[0]["best_validation_score"])  # the law's own score bounds every best from below
    assert all(float(x["best_validation_score"]) >= judged for x in rows)
    (law / "policy.json").write_text("{}")  # a resumed run reads its law from the checkpoint
    r = cli("train", "--resume", "--polish-steps", "2", "-o", str(out))
    assert r.returncode == 0, r.stderr

    base.save(law / "policy.json")
    cfg = config_from_argv([*args, "-o", str(tmp_path / "unit")]).resolved()
    trainer = FSPTrainer(cfg)
    trainer.start()
    try:
        ctx = trainer.ctx
        sample = [["mul", "0.1", "s2"], ["sin", "s0"]]
        wrapped = ctx.base.wrap(sample)
        assert ctx.base.core(wrapped) == sample and ctx.base.core([list(e) for e in ctx.base.expressions]) == [["0.0"]] * 2
        trainer._adopt(wrapped, ctx.run_phases())
        trainer.polish.begin([])
        fitter = trainer.polish.runs[0]["fitter"]
        mean, std = trainer.polish.moments.mean_std()  # inputs that never moved on the rollouts stay at their value
        n = ctx.spec.leg_inputs  # 21: 2 legs take the side by default (a law without it reads 20 of them)
        rows_in = mean + np.where(np.isfinite(std), std, 0.0) * np.random.default_rng(0).uniform(-2, 2, (64, n))
        act = lambda e: compile_program(Program(e, n), "numpy")(rows_in)  # noqa: E731
        assert np.allclose(act(fitter.policy()), act(wrapped), atol=1e-4)
        assert BaseLaw.from_state(ctx.base.state()).expressions == ctx.base.expressions
    finally:
        trainer.close()

    # --base-scale: a sample enters the law scaled, as a number of the policy (the polish tunes it), and a resumed
    # run keeps the factor it began with
    small = BaseLaw.read(base.expressions, ctx.spec.leg_inputs, "law", 0.1)
    wrapped = small.wrap(sample)
    assert wrapped[0][:3] == ["add", "mul", "0.1"] and small.core(wrapped) == [["mul", "0.1", *e] for e in sample]
    assert np.allclose(act(wrapped), 0.1 * act(sample) + act(base.expressions), atol=1e-9)
    assert BaseLaw.from_state(small.state()).scale == 0.1  # a checkpoint from before the flag: added as sampled
    assert BaseLaw.from_state({k: v for k, v in small.state().items() if k != "scale"}).scale == 1.0
    r = cli("train", *BASE, "--fit-top", "0", "--base-scale", "0.1", "-o", str(tmp_path / "x"))
    assert r.returncode == 2 and "--base-scale scales what the search adds to a base law" in r.stderr
    r = cli("train", *BASE, "--fit-top", "0", "--base", str(law / "policy.json"), "--base-scale", "0", "-o",
            str(tmp_path / "x"))
    assert r.returncode == 2 and "--base-scale must be above 0" in r.stderr and "Traceback" not in r.stderr

    solo = config_from_argv(["--method", "fsp", "--legs", "2", "--base", str(law / "policy.json"), "-o",
                             str(tmp_path / "solo")]).resolved()  # the Dim-X law un-shared: every global input
    assert solo.feedback_inputs_of(25) == tuple(f"s{k}" for k in range(25))
    zoo = "exports/fsp-dimx-legs2/policy.json"  # reads the side input: a run without it cannot take it
    r = cli("train", *BASE, "--fit-top", "0", "--no-side", "--base", zoo, "-o", str(tmp_path / "x"))
    assert r.returncode == 2 and "reads the side input s20; train with --side" in r.stderr
    r = cli("train", *BASE, "--fit-top", "0", "--side", "--base", zoo, "-o", str(tmp_path / "x"))
    assert r.returncode == 2 and "is not a linear law" in r.stderr and "Traceback" not in r.stderr
    r = cli("train", *BASE, "--base", str(law / "policy.json"), "-o", str(tmp_path / "x"))
    assert r.returncode == 2 and "--fit-top" in r.stderr
    r = cli("train", *BASE, "--fit-top", "0", "--base", str(law / "policy.json"), "--start-from", str(law / "policy.json"),
            "-o", str(tmp_path / "x"))
    assert r.returncode == 2 and "give one" in r.stderr
    r = cli("train", *BASE, "--fit-top", "0", "--base", "exports/hand_gait_8/policy.json", "-o", str(tmp_path / "x"))
    assert r.returncode == 2 and "--base exports/hand_gait_8/policy.json: a Dim-X policy for 8 legs" in r.stderr
