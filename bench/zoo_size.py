"""Figure 8 for the shipped zoos: expression size against distance, one point per entry, both zoos.

Reads every ``exports/fsp-dimx-legs<N>/`` and ``exports/fsp-dimx-legs<N>-compact/`` policy.json (tokens per
expression as stored, and the held-out distance and falls its run recorded in ``meta``), prints the table and
writes ``fig8_size_distance.png`` (default: into ``docs/zoo/``).
Usage:
    python bench/zoo_size.py [--out docs/zoo]
"""

from __future__ import annotations

import argparse
import re
from pathlib import Path

from fspgen.experiment.figures import draw_size
from fspgen.policy import Policy

ROOT = Path(__file__).resolve().parents[1]
ENTRY = re.compile(r"fsp-dimx-legs(\d+)(-compact)?$")


def entries() -> list[dict]:
    out = []
    for folder in sorted((ROOT / "exports").iterdir()):
        m = ENTRY.match(folder.name)
        if not m or not (folder / "policy.json").is_file():
            continue
        policy = Policy.load(folder / "policy.json")
        tokens = [len(e) for e in policy.expressions]
        out.append({"label": "compact zoo" if m.group(2) else "zoo", "legs": policy.legs, "size": max(tokens),
                    "tokens": tokens, "distance": policy.meta.get("validation_distance"),
                    "falls": policy.meta.get("validation_falls"), "folder": folder.name})
    return sorted(out, key=lambda e: (e["label"], e["legs"]))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "zoo")
    args = ap.parse_args()
    rows = [e for e in entries() if e["distance"] is not None]
    print("| entry | legs | tokens per expression | held-out distance (m) | held-out falls |")
    print("|---|---:|---|---:|---:|")
    for e in rows:
        falls = "—" if e["falls"] is None else f"{e['falls']:.1%}"
        print(f"| {e['folder']} | {e['legs']} | {'+'.join(map(str, e['tokens']))} | {e['distance']:.1f} | {falls} |")
    args.out.mkdir(parents=True, exist_ok=True)
    print(draw_size(rows, args.out))


if __name__ == "__main__":
    from fspgen.errors import guarded

    raise SystemExit(guarded("zoo_size.py", main))
