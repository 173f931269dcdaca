"""fspgen experiment on a cut-down grid: the files, their contents, and a rerun that redoes nothing."""

import csv
import signal
import subprocess
import sys
import time

from conftest import spawn

from fspgen.host import machine_label

ARGS = ["--budget", "smoke", "--set", "validate_episodes=1", "--set", "workers=1", "--episodes", "2"]


def test_experiment_writes_tables_figures_and_skips_finished_cells(tmp_path, cli):
    out = tmp_path / "exp"
    # dsp named first: the runner trains nn before it and hands that cell over as dsp's anchor
    r = cli("experiment", "--methods", "dsp,fsp-dimx,linear-dimx,nn", "--legs", "2", "--seeds", "0", *ARGS,
            "-o", str(out))
    assert r.returncode == 0, r.stderr[-2000:]
    rows = list(csv.DictReader((out / "results.csv").open()))
    assert sorted(r["method"] for r in rows) == ["dsp", "fsp-dimx", "linear-dimx", "nn"]
    dsp = next(r for r in rows if r["method"] == "dsp")
    assert f"--anchor {out / 'nn' / 'legs2' / 'seed0'}" in dsp["command"] and "--anchor-timesteps" not in dsp["command"]
    assert not (out / "dsp" / "legs2" / "seed0" / "anchor").exists()
    nn_row = next(ln for ln in (out / "tables.md").read_text().splitlines() if ln.startswith("| NN (baseline) |"))
    assert not nn_row.startswith("| NN (baseline) | — (21.5)")  # NN ran: ours shown at 2 legs
    fsp_row = next(ln for ln in (out / "tables.md").read_text().splitlines() if ln.startswith("| FSP w/ Dim-X |"))
    assert " weights (21.5)" in nn_row and " tokens (21.4)" in fsp_row  # Table I: the size beside the distance
    assert all(float(r["distance_mean"]) == float(r["distance_mean"]) and int(r["episodes"]) == 2 for r in rows)
    size = {r["method"]: (r["tokens"], r["weights"]) for r in rows}  # the size beside every distance
    assert size["nn"][0] == "" and int(size["nn"][1]) > 1000
    assert all(int(n) >= 1 for n in size["fsp-dimx"][0].split("+")) and size["fsp-dimx"][1] == ""
    tables = (out / "tables.md").read_text()
    for title in ("Table I", "Table II", "Table III", "Head to head", "Every cell", "Budgets"):
        assert title in tables
    cell = next(ln for ln in tables.splitlines() if ln.startswith("| linear-dimx | 2 | 0 | "))
    assert cell.count("|") == 10 and " tokens |" in cell  # distance, falls, size, walks at (min, steps), steps
    assert {"time_to_walk_s", "walked_at_env_steps"} <= set(rows[0])
    here = machine_label()  # the minutes are this machine's, and the budgets table says which it is
    assert all(r["machine"] == here for r in rows)
    budget_row = next(ln for ln in tables.splitlines() if ln.startswith("| fsp-dimx | 2 | 0 | smoke | "))
    assert f"| {here} |" in budget_row
    assert "(21.4)" in tables and "(193.9)" in tables and "(19.1)" in tables  # the paper beside ours
    assert "| — (22.5) |" in tables  # NN not run at 4 legs: ours "—", the paper's value still shown
    for name in ("fig4_distance.png", "fig5_train_time.png", "fig6_inference.png", "fig7_learning_curves.png", "fig8_size_distance.png",
                 "fsp-dimx_legs2.gif"):
        assert (out / name).stat().st_size > 1000
    result = out / "fsp-dimx" / "legs2" / "seed0" / "result.json"
    stamp = result.stat().st_mtime_ns
    again = cli("experiment", "--methods", "fsp-dimx", "--legs", "2", "--seeds", "0", *ARGS, "--no-gifs",
                "-o", str(out))
    assert again.returncode == 0 and "finished before, skipped" in again.stdout
    assert result.stat().st_mtime_ns == stamp
    # a smaller grid into the same folder: the folder's tables still hold every finished cell
    assert sorted(r["method"] for r in csv.DictReader((out / "results.csv").open())) == ["dsp", "fsp-dimx",
                                                                                        "linear-dimx", "nn"]


def test_interrupted_experiment_resumes_without_redoing_cells(tmp_path, cli):
    out = tmp_path / "exp"
    grid = ["experiment", "--methods", "linear-dimx", "--legs", "2", *ARGS, "--no-gifs", "-o", str(out)]
    assert cli(*grid, "--seeds", "0").returncode == 0  # cell 0 finished (0.1 min)
    first = out / "linear-dimx" / "legs2" / "seed0" / "result.json"
    second = out / "linear-dimx" / "legs2" / "seed1"
    stamp = first.stat().st_mtime_ns
    # cell 1 gets 10000 ARS steps, so the interrupt lands while it trains however fast the machine
    proc = spawn([sys.executable, "-m", "fspgen", *grid, "--seeds", "0,1", "--set", "ars_steps=10000"],
                 stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 180
    while not (second / "metrics.csv").exists() and time.time() < deadline:
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=120)
    log = out / "linear-dimx" / "legs2" / "seed1.log"
    why = f"stdout: {stdout[-800:]}\nstderr: {stderr[-800:]}\nlog: {log.read_text()[-800:] if log.exists() else '-'}"
    assert proc.returncode == 130, why
    assert "finished before, skipped" in stdout and not (second / "result.json").exists(), why
    r = cli(*grid, "--seeds", "0,1", "--set", "ars_steps=2")  # cell 1 resumes and ends at its budget
    assert r.returncode == 0, r.stderr[-2000:]
    assert first.stat().st_mtime_ns == stamp and (second / "result.json").exists()
    assert "finished before, skipped" in r.stdout


def test_unknown_methods_are_named(tmp_path, cli):
    r = cli("experiment", "--methods", "fsp-dimx,ppo,sac", "-o", str(tmp_path / "x"))
    assert r.returncode == 2 and "ppo, sac not available" in r.stderr and r.stderr.count("\n") == 1


def test_a_value_repeated_in_a_grid_flag_names_its_cell_once():
    from fspgen.experiment.grid import Cell, grid

    assert grid("linear-dimx,fsp-dimx,linear-dimx", "4,2,4", "1,0,1") == [
        Cell(m, n, s) for m in ("linear-dimx", "fsp-dimx") for n in (4, 2) for s in (1, 0)]


def test_learning_curve_counts_every_row_s_steps_and_keeps_only_records(tmp_path):
    from fspgen.experiment.grid import learning_curve

    (tmp_path / "metrics.csv").write_text("iteration,env_steps,wall_seconds,best_validation_distance\n"
                                          "1,1000,30,\n2,1000,60,3.5\n3,2000,120,7.25\n")
    curve = learning_curve(tmp_path)
    assert curve.steps == (2000.0, 4000.0) and curve.minutes == (1.0, 2.0) and curve.best == (3.5, 7.25)
    assert learning_curve(tmp_path / "none").best == ()  # a cell with no metrics yet: no points


def test_head_to_head_leads_by_distance_among_controllers_that_do_not_fall():
    from fspgen.experiment.report import leader, tables, work_note

    def cell(method, legs, seed, distance, falls):
        return {"method": method, "legs": legs, "seed": seed, "distance_mean": distance, "distance_std": 1.0,
                "falls": falls, "episodes": 100, "tokens": [12, 20], "time_to_walk_s": 120.0, "wall_s": 600.0,
                "budget": "default", "iterations": 3, "env_steps": 1000, "command": "fspgen train"}

    fsp, lin = cell("fsp-dimx", 4, 0, 50.0, 0), cell("linear-dimx", 4, 0, 73.0, 16)
    assert leader(fsp, lin) == "fsp-dimx (the other falls in over 5%)"  # farther, but it falls in 16 of 100
    assert leader(dict(fsp, falls=5), dict(lin, falls=5)) == "linear-dimx by 23.0 m"  # 5 in 100 is within the bar
    assert leader(dict(fsp, falls=9), lin).startswith("neither") and leader(fsp, dict(lin, distance_mean=50.0, falls=0)) == "level"
    text = tables([fsp, lin, cell("fsp-dimx", 8, 0, 80.0, 0)], "fspgen experiment")
    rows = [ln for ln in text.split("### Head to head")[1].split("###")[0].splitlines() if ln.startswith("| 4 |")]
    assert len(rows) == 1 and "50.00 m, 0/100 falls, 20 tokens" in rows[0] and "| 2.0 / — | 10.0 / 1k |" in rows[0]
    assert "unequal work" not in rows[0]
    # work is what makes the comparison fair: cells that did not do the same say so beside the leader
    assert work_note(dict(fsp, env_steps=10_200_000), dict(lin, env_steps=2_200_000)) == \
        "; unequal work: 10.20M against 2.20M steps"
    assert work_note(dict(fsp, env_steps=4_000_000), dict(lin, env_steps=3_700_000)) == ""
    assert "| 8 |" not in text.split("### Head to head")[1].split("###")[0]  # linear did not run at 8 legs
    unequal = tables([dict(fsp, env_steps=10_200_000, walked_at_env_steps=900_000), lin], "fspgen experiment")
    assert "| 2.0 / 900k | 10.0 / 10.20M |" in unequal and "unequal work: 10.20M against 1k steps" in unequal


def test_a_run_trained_apart_is_adopted_as_its_own_cell(tmp_path, cli):
    """``--adopt RUN``: a TD3 run trained outside the grid becomes the cell of its own method, legs and seed,
    evaluated like one the grid trained, shown with its own command and work (never the grid's budget); adopting
    it again is a no-op, and a cell is never overwritten by another run."""
    import json

    run = tmp_path / "td3"
    r = cli("train", "--method", "nn", "--legs", "2", "--seed", "3", "--budget", "smoke", "--timesteps", "2000",
            "--workers", "1", "-o", str(run))
    assert r.returncode == 0, r.stderr[-2000:]
    out = tmp_path / "exp"
    grid = ["experiment", "--methods", "linear-dimx", "--legs", "2", "--seeds", "3", *ARGS, "--no-gifs", "-o", str(out)]
    r = cli(*grid, "--adopt", str(run))
    assert r.returncode == 0, r.stderr[-2000:]
    assert "nn 2 legs seed 3: adopted, evaluating" in r.stdout
    rows = {x["method"]: x for x in csv.DictReader((out / "results.csv").open())}
    assert set(rows) == {"linear-dimx", "nn"}
    nn = rows["nn"]
    assert (nn["legs"], nn["seed"], nn["budget"], nn["episodes"]) == ("2", "3", "adopted", "2")
    assert nn["command"].startswith("fspgen train --method nn --legs 2 --seed 3 ") and "--timesteps 2000" in nn["command"]
    assert "adopted" in nn["command"] and "--output" not in nn["command"] and "--workers" not in nn["command"]
    assert int(nn["env_steps"]) == 2000
    cell = out / "nn" / "legs2" / "seed3"
    assert (cell / "policy.json").read_bytes() == (run / "policy.json").read_bytes()
    assert not (cell / "checkpoint.pt").exists()
    stamp = (cell / "result.json").stat().st_mtime_ns
    again = cli(*grid, "--adopt", str(run / "policy.json"))  # the same policy: nothing to do
    assert again.returncode == 0 and (cell / "result.json").stat().st_mtime_ns == stamp
    other = tmp_path / "other"
    other.mkdir()
    doc = json.loads((run / "policy.json").read_text())
    doc["meta"]["validation_distance"] = 1.0  # another policy for the same cell
    (other / "policy.json").write_text(json.dumps(doc))
    r = cli(*grid, "--adopt", str(other))
    assert r.returncode != 0 and "already holds another adopted run" in r.stderr and "Traceback" not in r.stderr
    doc["meta"]["method"] = "linear-dimx"  # the cell the grid trained is never overwritten
    doc["meta"]["seed"] = 3
    (other / "policy.json").write_text(json.dumps(doc))
    r = cli(*grid, "--adopt", str(other))
    assert r.returncode != 0 and "already holds a run the grid trained" in r.stderr
    doc["meta"]["method"] = "bogus"
    (other / "policy.json").write_text(json.dumps(doc))
    r = cli(*grid, "--adopt", str(other))
    assert r.returncode != 0 and "no known method" in r.stderr and "Traceback" not in r.stderr


def test_an_adopted_run_counts_the_stages_it_trained_first(tmp_path, cli):
    """An FSP run with a base law (``--base-steps``, the 2-leg default) adopted as a cell keeps the law's work:
    its environment steps are the run's own meta's (law and search), as a cell the grid trained counts them."""
    import json

    run = tmp_path / "fsp"
    r = cli("train", "--legs", "2", "--seed", "4", "--base-steps", "2", "--iterations", "1", "--batch-size", "8",
            "--episode-steps", "60", "--episodes", "1", "--polish-steps", "0", "--validate-episodes", "1",
            "--confirm-episodes", "1", "--stall-steps", "30", "--workers", "1", "-o", str(run))
    assert r.returncode == 0, r.stderr[-2000:]
    assert (run / "base" / "done").exists()
    out = tmp_path / "exp"
    r = cli("experiment", "--methods", "linear-dimx", "--legs", "2", "--seeds", "4", *ARGS, "--no-gifs", "-o", str(out),
            "--adopt", str(run))
    assert r.returncode == 0, r.stderr[-2000:]
    rows = {x["method"]: x for x in csv.DictReader((out / "results.csv").open())}
    meta = json.loads((run / "policy.json").read_text())["meta"]
    own = sum(int(float(x["env_steps"])) for x in csv.DictReader((run / "metrics.csv").open()))
    assert int(rows["fsp-dimx"]["env_steps"]) == meta["env_steps"] > own  # the base law's steps are counted
    assert (out / "fsp-dimx" / "legs2" / "seed4" / "base" / "done").exists()
    # a stage that is a link to elsewhere is refused in one line, before the cell is written
    linked = tmp_path / "linked"
    linked.mkdir()
    for name in ("policy.json", "metrics.csv"):
        (linked / name).write_bytes((run / name).read_bytes())
    (linked / "base").symlink_to(run / "base")
    r = cli("experiment", "--methods", "linear-dimx", "--legs", "2", "--seeds", "4", *ARGS, "--no-gifs",
            "-o", str(tmp_path / "exp2"), "--adopt", str(linked))
    assert r.returncode == 2 and "is a symbolic link" in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "exp2" / "fsp-dimx").exists()


def test_grids_side_by_side_into_one_folder_do_not_trip_over_each_other(tmp_path, cli):
    """Two invocations into one folder at once (the README's way to use two cores) each check that they can write
    it; a check that wrote and removed one shared file name failed the second with 'No such file or directory'."""
    import subprocess as sp

    out = tmp_path / "exp"
    (out / ".fspgen-write-test").mkdir(parents=True)  # the old shared name, taken: the check must not need it
    grid = [sys.executable, "-m", "fspgen.cli", "experiment", "--legs", "2", "--seeds", "0", *ARGS, "--no-gifs",
            "-o", str(out)]
    runs = [sp.Popen(grid + ["--methods", m], stdout=sp.PIPE, stderr=sp.PIPE, text=True)
            for m in ("linear-dimx", "linear")]
    for p in runs:
        _, err = p.communicate(timeout=600)
        assert p.returncode == 0, err[-2000:]
    assert all((out / m / "legs2" / "seed0" / "result.json").is_file() for m in ("linear", "linear-dimx"))
