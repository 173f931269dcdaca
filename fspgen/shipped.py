"""The policies shipped in ``exports/``; ``python -m fspgen.shipped [REPO]`` regenerates their exports.

Three kinds: the hand-written example gaits (``hand_gait_<N>/``, policy.json included, all
generated here), the trained zoo (``fsp-dimx-legs<N>/``, and ``fsp-dimx-sides-legs<N>/`` trained with a side for
each leg, docs/leg-identity-2026-12-18.md: the policy.json is a training
result copied in by ``bench/zoo.py``; its C and Python exports are generated here) and the trained
TD3 networks it is measured against (``nn-legs<N>/``, ``nn-dimx-legs<N>/``: copied in by
``bench/nn_zoo.py``, exported here like the zoo), and the linear baselines' trained laws (``linear-legs<N>/``,
``linear-dimx-legs<N>/``: copied in by ``bench/linear_zoo.py``). A test
compares the files on disk with what this module would write, so no shipped export drifts
from the exporter.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from .export import render, targets
from .gaits import hand_gait
from .policy import Policy

if TYPE_CHECKING:
    from .nn_policy import NNPolicy

SHIPPED_LEGS = (2, 8, 32)
ZOO_GLOBS = ("exports/fsp-dimx-legs*/policy.json", "exports/fsp-dimx-sides-legs*/policy.json")
NETWORK_GLOBS = ("exports/nn-legs*/policy.json", "exports/nn-dimx-legs*/policy.json")
LINEAR_GLOBS = ("exports/linear-legs*/policy.json", "exports/linear-dimx-legs*/policy.json")


def zoo_policies(root: Path) -> dict[str, Policy]:
    """Folder (relative to the repository ``root``) -> trained policy, for every zoo entry present."""
    return {str(p.parent.relative_to(root)): Policy.load(p) for glob in ZOO_GLOBS for p in sorted(root.glob(glob))}


def linear_policies(root: Path) -> dict[str, Policy]:
    """Folder -> trained linear law, for every shipped one (the linear baselines' laws)."""
    return {str(p.parent.relative_to(root)): Policy.load(p) for glob in LINEAR_GLOBS for p in sorted(root.glob(glob))}


def network_policies(root: Path) -> dict[str, "NNPolicy"]:
    """Folder -> trained TD3 network, for every shipped one (the NN rows' policies, exported like the zoo)."""
    from .policy import load_policy

    return {str(p.parent.relative_to(root)): load_policy(p) for glob in NETWORK_GLOBS for p in sorted(root.glob(glob))}


def export_files(policy: "Policy | NNPolicy", folder: str) -> dict[str, str]:
    """Relative path -> text of every registered target's export of one shipped policy."""
    return {f"{folder}/{name}": text for lang in targets.names()
            for name, text in render(policy, lang, source="policy.json").items()}


def expected_files(root: Path) -> dict[str, str]:
    """Relative path -> text of every shipped file of the repository at ``root``."""
    files: dict[str, str] = {}
    for legs in SHIPPED_LEGS:
        policy = hand_gait(legs)
        folder = f"exports/hand_gait_{legs}"
        files[f"{folder}/policy.json"] = json.dumps(policy.to_dict(), indent=2) + "\n"
        files |= export_files(policy, folder)
    for folder, policy in (zoo_policies(root) | linear_policies(root) | network_policies(root)).items():
        files |= export_files(policy, folder)
    return files


def main(argv: list[str] | None = None) -> None:
    """Rewrite the shipped files of the repository given (default: the current directory)."""
    args = sys.argv[1:] if argv is None else argv
    root = Path(args[0] if args else ".").resolve()
    if not (root / "exports").is_dir():
        raise SystemExit(f"{root}: no exports/ folder; run this from the fspgen repository or pass its path")
    for rel, text in expected_files(root).items():
        path = root / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
        print(rel)


if __name__ == "__main__":
    main()
