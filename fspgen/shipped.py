"""The example policies shipped in ``exports/``; ``python -m fspgen.shipped`` regenerates them.

A test compares the files on disk with what this module would write, so the
shipped exports never drift from the exporter.
"""

from __future__ import annotations

import json
from pathlib import Path

from .export import render
from .gaits import hand_gait

ROOT = Path(__file__).resolve().parents[1]
SHIPPED_LEGS = (2, 8, 32)


def expected_files() -> dict[str, str]:
    """Relative path -> text of every shipped file."""
    files: dict[str, str] = {}
    for legs in SHIPPED_LEGS:
        policy = hand_gait(legs)
        folder = f"exports/hand_gait_{legs}"
        files[f"{folder}/policy.json"] = json.dumps(policy.to_dict(), indent=2) + "\n"
        for lang in ("c", "python"):
            for name, text in render(policy, lang, source="policy.json").items():
                files[f"{folder}/{name}"] = text
    return files


def main() -> None:
    for rel, text in expected_files().items():
        path = ROOT / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
        print(path.relative_to(ROOT))


if __name__ == "__main__":
    main()
