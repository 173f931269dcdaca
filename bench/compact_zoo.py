"""Ship compact policies as the compact zoo in ``exports/fsp-dimx-legs<N>-compact/``.

A compact entry has every expression within ``--max-tokens`` tokens (32) as policy.json stores it. Each SOURCE
is a run folder of ``fspgen train --max-tokens 32`` (its policy.json) or a policy.json; a default zoo entry that is
already within the limit (``exports/fsp-dimx-legs4/policy.json``) is shipped as its own compact entry, and its
README says so. For each source this script refuses a policy over the limit or one that misses the bar (the
paper's Table I distance with at most 5 falls in 100 under ``fspgen eval --episodes 100``), then copies it in,
writes its C and Python exports (``fspgen.shipped``, so a test catches drift), runs ``fspgen verify`` (host C,
Python and the AVR where the walker fits) and ``fspgen bench`` (host C ns per step), and writes the README.

Usage:
    python bench/compact_zoo.py SOURCE [SOURCE ...] [--max-tokens 32]
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
from pathlib import Path

from zoo import ROOT, avr_text, verify

from fspgen.errors import FspgenError
from fspgen.host import cpu_name
from fspgen.paper import TABLE_I_FSP_DIMX
from fspgen.policy import Policy
from fspgen.shipped import export_files
from fspgen.show import show

EPISODES = 100
MAX_FALLS = 5


def cli_json(*args: str) -> dict:
    r = subprocess.run([sys.executable, "-m", "fspgen.cli", *args, "--json"], capture_output=True, text=True)
    if r.returncode != 0:
        raise FspgenError(f"fspgen {args[0]} failed: {r.stderr.strip()}")
    return json.loads(r.stdout)


def default_entry(path: Path) -> bool:
    """Whether ``path`` is a policy.json of the default zoo (``exports/fsp-dimx-legs<N>/``)."""
    return path.parent.parent == ROOT / "exports" and not path.parent.name.endswith("-compact")


def command_of(policy: Policy, source: Path) -> str:
    """The command that trained the policy, from the settings its meta records."""
    a = policy.meta.get("args", {})
    if default_entry(source):  # the command its README records (trained under the former wall-clock budgets)
        for line in (source.parent / "README.md").read_text().splitlines():
            if line.strip().startswith("fspgen train"):
                return line.strip() + f"    # from {source.parent.relative_to(ROOT)}/README.md"
    flags = [f"--method {a.get('method', 'fsp-dimx')}", f"--legs {policy.legs}", f"--seed {a.get('seed', 0)}"]
    if a.get("max_tokens"):
        flags.append(f"--max-tokens {a['max_tokens']}")
    if a.get("prune_at", 0.5) != 0.5:
        flags.append(f"--prune-at {a['prune_at']:g}")
    return "fspgen train " + " ".join(flags) + " --workers 1"


def readme(policy: Policy, source: Path, ev: dict, report: dict, ns: dict, machine: str) -> str:
    legs, meta = policy.legs, policy.meta
    checks = report["checks"]
    avr_line = avr_text(report, legs)
    timing = meta.get("timing", {})
    wall = timing.get("wall_seconds", meta.get("wall_seconds"))
    walked = timing.get("time_to_walk_seconds", meta.get("time_to_walk_seconds"))
    same = default_entry(source)
    origin = ("The default zoo's entry, shipped again as the compact one: its expressions are already within "
              "the limit." if same else "A compact run: the search samples at most 28 tokens, the polish fits "
              "the structure's own numbers and prunes its feedback law to the terms that fit "
              "(`fspgen/train/fsp/compact.py`).")
    tokens = " / ".join(str(len(e)) for e in policy.expressions)
    budget = ", ".join(part for key, part in (("iterations", "{:,} search iterations"), ("polish_steps", "{:,} polish "
                       "steps"), ("env_steps", "{:,} environment steps")) if key in meta for part in [part.format(meta[key])])
    return f"""# FSP w/ Dim-X, {legs} legs, compact (every expression ≤ 32 tokens)

{origin} Trained on this project's 2-core development machine ({machine}) by:

    {command_of(policy, source)}

| | |
|---|---|
| work | {budget} |
| wall time | {f"{wall / 60:.1f} min" if wall else "—"} |
| time-to-walk (held-out ≥ paper's {TABLE_I_FSP_DIMX[legs]} m) | {f"{walked / 60:.1f} min" if walked is not None else "—"} |
| `fspgen eval --episodes {ev['episodes']}` (seeds 1000…) | {ev['distance_mean']:.2f} ± {ev['distance_std']:.2f} m, falls {ev['falls']}/{ev['episodes']} (return {ev['return_mean']:.1f} ± {ev['return_std']:.1f}) |
| paper, Table I | {TABLE_I_FSP_DIMX[legs]} m |
| tokens per expression (policy.json) | {tokens} |
| `fspgen verify` | {'PASS' if report['pass'] else 'FAIL'} ({', '.join(sorted(checks))}) |
| host C | {ns['c_host_O2']:.1f} ns per step (gcc -O2; `fspgen bench`) |
| AVR | {avr_line} |

Files: `policy.json` (the trained policy), `fsp_policy.h` / `fsp_policy.c` (C99 float32,
`fspgen export --lang c policy.json`), `fsp_policy.py` (stdlib Python,
`fspgen export --lang python policy.json`). Written by `python bench/compact_zoo.py`.

```
{show(policy)}
```
"""


def ship(source: Path, max_tokens: int, machine: str) -> None:
    path = source / "policy.json" if source.is_dir() else source
    policy = Policy.load(path)
    longest = max(len(e) for e in policy.expressions)
    if longest > max_tokens:
        raise FspgenError(f"{path}: an expression of {longest} tokens, over --max-tokens {max_tokens}")
    legs = policy.legs
    ev = cli_json("eval", str(path), "--episodes", str(EPISODES))
    bar = TABLE_I_FSP_DIMX[legs]
    ok = ev["distance_mean"] >= bar and ev["falls"] <= MAX_FALLS
    verdict = (f"{legs} legs: {ev['distance_mean']:.2f} m, {ev['falls']} falls in {EPISODES} "
               f"(bar {bar} m, ≤ {MAX_FALLS} falls), {longest} tokens")
    if not ok:
        print(verdict + ": misses the bar, not shipped")
        return
    folder = ROOT / "exports" / f"fsp-dimx-legs{legs}-compact"
    files = export_files(policy, str(folder.relative_to(ROOT)))
    report = verify(path, legs)
    ns = cli_json("bench", str(path))["ns_per_step"]
    folder.mkdir(parents=True, exist_ok=True)
    if path.resolve() != (folder / "policy.json").resolve():
        shutil.copyfile(path, folder / "policy.json")
    for rel, text in files.items():
        (ROOT / rel).write_text(text)
    (folder / "README.md").write_text(readme(policy, path, ev, report, ns, machine))
    print(f"{verdict}, verify {'PASS' if report['pass'] else 'FAIL'} -> {folder.relative_to(ROOT)}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("sources", nargs="+", type=Path, help="run folders or policy.json files")
    ap.add_argument("--max-tokens", type=int, default=32)
    ap.add_argument("--machine", default=cpu_name(), help="the CPU the policies were trained on, for the README")
    args = ap.parse_args()
    for source in args.sources:
        ship(source.resolve(), args.max_tokens, args.machine)


if __name__ == "__main__":
    from fspgen.errors import guarded

    raise SystemExit(guarded("compact_zoo.py", main))
