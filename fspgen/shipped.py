"""The policies shipped in ``exports/``; ``python -m fspgen.shipped`` regenerates their exports.

Two kinds: the hand-written example gaits (``hand_gait_<N>/``, policy.json included, all
generated here) and the trained zoo (``fsp-dimx-legs<N>/``: the policy.json is a training
result copied in by ``bench/zoo.py``; its C and Python exports are generated here). A test
compares the files on disk with what this module would write, so no shipped export drifts
from the exporter.
"""

from __future__ import annotations

import json
from pathlib import Path

from .export import render
from .gaits import hand_gait
from .policy import Policy

ROOT = Path(__file__).resolve().parents[1]
SHIPPED_LEGS = (2, 8, 32)
ZOO_GLOB = "exports/fsp-dimx-legs*/policy.json"


def zoo_policies() -> dict[str, Policy]:
    """Folder (relative to the repository) -> trained policy, for every zoo entry present."""
    return {str(p.parent.relative_to(ROOT)): Policy.load(p) for p in sorted(ROOT.glob(ZOO_GLOB))}


def export_files(policy: Policy, folder: str) -> dict[str, str]:
    """Relative path -> text of the C and Python exports of one shipped policy."""
    return {f"{folder}/{name}": text for lang in ("c", "python")
            for name, text in render(policy, lang, source="policy.json").items()}


def expected_files() -> dict[str, str]:
    """Relative path -> text of every shipped file."""
    files: dict[str, str] = {}
    for legs in SHIPPED_LEGS:
        policy = hand_gait(legs)
        folder = f"exports/hand_gait_{legs}"
        files[f"{folder}/policy.json"] = json.dumps(policy.to_dict(), indent=2) + "\n"
        files |= export_files(policy, folder)
    for folder, policy in zoo_policies().items():
        files |= export_files(policy, folder)
    return files


def main() -> None:
    for rel, text in expected_files().items():
        path = ROOT / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
        print(path.relative_to(ROOT))


if __name__ == "__main__":
    main()
