"""Ship a trained linear law as ``exports/<method>-legs<N>/``: the baselines' symbolic laws, in the zoo's form.

A linear law is as small and as readable as the zoo's expressions (one weight per input and joint), so a
user comparing controllers wants it shipped the same way: the policy file, its C and Python exports (written
by ``fspgen.shipped``, drift-tested like the zoo's), ``fspgen verify`` with the ATmega328P, and a README with
its training commands and budget in environment steps, ``fspgen eval --episodes 100``, the host C's ns per step
and, at 2 legs, the return on gymnasium's own BipedalWalker-v3. A run started ``--start-from`` an earlier law
(the two-stage 2-leg law: shared, then un-shared) is documented with both commands and their summed work; the
earlier run's policy.json must still be where the run read it.

Usage:
    python bench/linear_zoo.py RUN_DIR [RUN_DIR ...]     # run folders of fspgen train --method linear / linear-dimx
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

from nn_zoo import EVAL_EPISODES, fspgen
from zoo import ROOT, avr_text, ship_main, stock_line, verify

from fspgen.errors import FspgenError
from fspgen.experiment.grid import timing_of
from fspgen.policy import Policy
from fspgen.shipped import export_files
from fspgen.show import show
from fspgen.symbolic.tokens import parse_constant

METHODS = ("linear", "linear-dimx")
STAGES = ("The first stage is the shared leg law of `linear-dimx`; the next starts from it un-shared (each leg its "
          "own copy, `fspgen/unshare.py`) and lets ARS tune the legs apart and couple each to the other leg: the "
          "shared law stops at its class ceiling, the global one climbs from there. A stage with `--max-terms K` "
          "keeps each joint's K largest weights on the normalised inputs and retunes those alone "
          "(docs/benchmark-2026-12-18.md).")


def relative(path: str) -> str:
    """``path`` as the README's reader would type it in the repository (a run may record an absolute one)."""
    p = Path(path)
    return str(p.relative_to(ROOT)) if p.is_absolute() and p.is_relative_to(ROOT) else path


def command(meta: dict) -> str:
    """The ``fspgen train`` command line that trained a linear run (its defaults left out)."""
    a = meta["args"]
    line = f"fspgen train --method {meta['method']} --legs {a['legs']} --seed {meta['seed']} --workers 1"
    line += f" --ars-steps {a['ars_steps']}"
    if a.get("start_from"):
        line += f" --start-from {relative(a['start_from'])}"
    if a.get("max_terms"):
        line += f" --max-terms {a['max_terms']}"
    return f"{line} -o {relative(a['output'])}"


def lineage(policy: Policy, run: Path) -> list[dict]:
    """The meta of every stage that trained ``policy``, the first stage first."""
    stages = [policy.meta]
    while stages[0]["args"].get("start_from"):
        path = Path(stages[0]["args"]["start_from"])
        if not path.is_file():
            raise FspgenError(f"{run}: its start {path} is gone; ship from the folder the runs were trained in")
        stages.insert(0, Policy.load(path).meta)
    return stages


def ship(run: Path, machine: str) -> Path:
    """Copy ``run``'s law into exports/, export, verify, evaluate and write its README; the folder."""
    policy = Policy.load(run / "policy.json")
    method = policy.meta.get("method")
    if method not in METHODS:
        raise FspgenError(f"{run}: not a linear law (fspgen train --method linear or linear-dimx)")
    compact = "-compact" if policy.meta["args"].get("max_terms") else ""  # --max-terms: the compact zoo's kind
    folder = ROOT / "exports" / f"{method}-legs{policy.legs}{compact}"
    report = verify(run / "policy.json", policy.legs)
    if not report["pass"]:
        raise FspgenError(f"{run}: verify FAIL; not shipped")
    stages = lineage(policy, run)
    folder.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(run / "policy.json", folder / "policy.json")
    for rel, text in export_files(policy, str(folder.relative_to(ROOT))).items():
        (ROOT / rel).write_text(text)
    ev = fspgen("eval", str(folder / "policy.json"), "--episodes", str(EVAL_EPISODES), "--json")
    bench = fspgen("bench", str(folder / "policy.json"), "--json")
    if ev.returncode or bench.returncode:
        raise FspgenError(f"{run}: eval or bench failed: {(ev.stderr or bench.stderr).strip()}")
    stock = stock_line(folder) if policy.legs == 2 else ""
    (folder / "README.md").write_text(readme(policy, stages, json.loads(ev.stdout), json.loads(bench.stdout),
                                             report, machine, stock))
    return folder


def readme(policy: Policy, stages: list[dict], ev: dict, bench: dict, report: dict, machine: str,
           stock: str) -> str:
    commands = "\n".join(f"    {command(meta)}" for meta in stages)
    steps = sum(meta["env_steps"] for meta in stages)
    wall = sum(timing_of(meta).get("wall_seconds") or 0.0 for meta in stages)
    numbers = sum(parse_constant(tok) is not None for e in policy.expressions for tok in e)
    ns = bench["ns_per_step"].get("c_host_O2", float("nan"))
    kind = "shared by both legs (Dim-X)" if policy.dimx else "one per joint, on the global observation"
    return f"""# Linear ARS ({policy.meta['method']}), {policy.legs} legs

A linear law a = clip(b + W s), {kind}, trained on a 2-core development machine ({machine}) by
ARS (V2-t: inputs normalised by their running mean and spread), one worker{', in ' + str(len(stages)) + ' stages' if len(stages) > 1 else ''}:

{commands}

{STAGES if len(stages) > 1 else ''}

| | |
|---|---|
| environment steps{' (all stages)' if len(stages) > 1 else ''} | {steps:,} |
| wall time{' (all stages)' if len(stages) > 1 else ''} | {wall / 60:.1f} min |
| held-out when picked | {policy.meta['validation_distance']:.1f} m, return {policy.meta['validation_return']:.1f} ({policy.meta['validation_episodes']} episodes) |
| `fspgen eval --episodes {ev['episodes']}` (seeds 1000…) | {ev['distance_mean']:.2f} ± {ev['distance_std']:.2f} m, falls {ev['falls']}/{ev['episodes']} |
| size | {len(policy.expressions)} expressions of {max(len(e) for e in policy.expressions)} tokens, {numbers} numbers |
| host C, gcc -O2 | {ns:,.0f} ns per step |
| AVR | {avr_text(report, policy.legs)} |
| `fspgen verify` | {'PASS' if report['pass'] else 'FAIL'} ({', '.join(sorted(report['checks']))}) |
{stock}
Files: `policy.json` (the law), `fsp_policy.h` / `fsp_policy.c` (C99 float32,
`fspgen export --lang c policy.json`), `fsp_policy.py` (stdlib Python, `fspgen export --lang python policy.json`).

```
{show(policy)}
```
"""


if __name__ == "__main__":
    from fspgen.errors import guarded

    raise SystemExit(guarded("linear_zoo.py", lambda: ship_main(__doc__, ship, "fspgen train --method linear / linear-dimx")))
