"""Ship trained TD3 networks as ``exports/nn-legs<N>/`` and ``exports/nn-dimx-legs<N>/``: the NN rows' policies.

Table III's symbolic-vs-network ratio means something only on networks that walk, and a user comparing the
symbolic zoo with TD3 wants the network in the same form: the policy file, its C and Python exports (written by
``fspgen.shipped``, drift-tested like the zoo's), ``fspgen verify`` on the host, and a README with the budget
(environment steps, wall time, machine), ``fspgen eval --episodes 100``, the C's ns per step and, at 2 legs,
the return on gymnasium's own BipedalWalker-v3 beside rl-zoo's published TD3 score (the network through
fspgen's numpy evaluator, which verify matches with the exports: the stdlib Python export is too slow for
100 episodes of a 400-300 network).

Usage:
    python bench/nn_zoo.py RUN_DIR [RUN_DIR ...]     # run folders of fspgen train --method nn / nn-dimx
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

from zoo import ROOT, STOCK_EPISODES, ship_main, table_cell

from fspgen.errors import FspgenError
from fspgen.experiment.grid import timing_of
from fspgen.nn_policy import NNPolicy
from fspgen.policy import load_policy
from fspgen.shipped import export_files

RL_ZOO_TD3_BIPEDAL = (305.990, 56.886, 224)
"""rl-baselines3-zoo's benchmark.md, TD3 on BipedalWalker-v3 after 1M steps: mean return, std, eval episodes."""
EVAL_EPISODES = 100


def fspgen(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "fspgen.cli", *args], capture_output=True, text=True)


def ship(run: Path, machine: str) -> Path:
    """Copy ``run``'s policy into exports/, export, verify, evaluate and write its README; the folder."""
    policy = load_policy(run / "policy.json")
    if not isinstance(policy, NNPolicy):
        raise FspgenError(f"{run}: not a network policy (fspgen train --method nn or nn-dimx)")
    method = policy.meta["method"]
    folder = ROOT / "exports" / f"{method}-legs{policy.legs}"
    files = export_files(policy, str(folder.relative_to(ROOT)))
    verify = fspgen("verify", str(run / "policy.json"), "--json")
    if verify.returncode not in (0, 1):
        raise FspgenError(f"{run}: verify failed to run: {verify.stderr.strip()}")
    report = json.loads(verify.stdout)
    if not report["pass"]:
        raise FspgenError(f"{run}: verify FAIL; not shipped")
    folder.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(run / "policy.json", folder / "policy.json")
    for rel, text in files.items():
        (ROOT / rel).write_text(text)
    ev = fspgen("eval", str(folder / "policy.json"), "--episodes", str(EVAL_EPISODES), "--json")
    bench = fspgen("bench", str(folder / "policy.json"), "--json")
    if ev.returncode or bench.returncode:
        raise FspgenError(f"{run}: eval or bench failed: {(ev.stderr or bench.stderr).strip()}")
    stock = ""
    if policy.legs == 2:
        from stock_bipedal import STOCK_HELP, measure, summary

        mean, std, episodes = RL_ZOO_TD3_BIPEDAL
        stock = (f"| {STOCK_HELP} | {table_cell(summary(measure(folder, STOCK_EPISODES, reference=True)))} |\n"
                 f"| rl-zoo's TD3 on BipedalWalker-v3 (benchmark.md, 1M steps) | {mean:.1f} ± {std:.1f} over "
                 f"{episodes} episodes |\n")
    text = readme(policy, json.loads(ev.stdout), json.loads(bench.stdout), report, machine, stock, run)
    (folder / "README.md").write_text(text)
    return folder


def readme(policy: NNPolicy, ev: dict, bench: dict, report: dict, machine: str, stock: str, run: Path) -> str:
    meta, args = policy.meta, policy.meta["args"]
    wall = timing_of(meta).get("wall_seconds")
    sizes = " → ".join([str(policy.weights[0].shape[1]), *(str(w.shape[0]) for w in policy.weights)])
    weights = sum(w.size + b.size for w, b in zip(policy.weights, policy.biases))
    ns = bench["ns_per_step"]
    command = (f"fspgen train --method {meta['method']} --legs {policy.legs} --seed {meta['seed']} "
               f"--engine {args.get('engine', 'sb3')} --timesteps {args['timesteps']} -o {run.name}")
    return f"""# TD3 ({meta['method']}), {policy.legs} legs

The network this project's NN rows are measured with: rl-zoo's TD3 settings for BipedalWalker-v3
(`fspgen/train/nn/config.py`), trained on a 2-core development machine ({machine}) by

    {command}

(resumed across several runs; `--resume` continues a run where it stopped). The run's target was
{args['timesteps']:,} environment steps; this is its best actor on held-out episodes.

| | |
|---|---|
| environment steps when this actor was picked | {meta['timesteps']:,} (held-out: {meta['validation_distance']:.1f} m, return {meta['validation_return']:.1f}) |
| wall time of the run so far | {wall / 3600 if wall else float('nan'):.1f} h |
| `fspgen eval --episodes {ev['episodes']}` (seeds 1000…) | {ev['distance_mean']:.2f} ± {ev['distance_std']:.2f} m, falls {ev['falls']}/{ev['episodes']} |
| network | {sizes} ({weights:,} weights), ReLU hidden, tanh out |
| host C, gcc -O2 | {ns.get('c_host_O2', float('nan')):,.0f} ns per step |
| `fspgen verify` | {'PASS' if report['pass'] else 'FAIL'} ({', '.join(sorted(report['checks']))}) |
{stock}
Files: `policy.json` (the network), `fsp_policy.h` / `fsp_policy.c` (C99 float32,
`fspgen export --lang c policy.json`), `fsp_policy.py` (stdlib Python, `fspgen export --lang python policy.json`).
"""


if __name__ == "__main__":
    from fspgen.errors import guarded

    raise SystemExit(guarded("nn_zoo.py", lambda: ship_main(__doc__, ship, "fspgen train --method nn / nn-dimx")))
