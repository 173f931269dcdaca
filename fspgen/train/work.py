"""A run's work as its metrics.csv records it: environment steps, wall seconds, and when it first walked.

The counters a trainer keeps (``Trainer.work_steps``, ``walked_at_steps``) summarise these rows; a resume recounts
them from the file, after the work of the stages the run trained first (``Trainer.count_stage``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from .base import Trainer


def count_rows(rows: list[dict[str, str]], walk: float) -> dict[str, Any]:
    """The work a metrics.csv records: its environment steps and wall seconds, and the steps and seconds spent
    when its held-out record first reached ``walk`` (None: never). Raises ValueError on a number that is not one."""
    steps, wall, walked_steps, walked_wall = 0, 0.0, None, None
    for row in rows:
        steps += int(float(row.get("env_steps") or 0))
        wall = float(row.get("wall_seconds") or wall)
        if walked_steps is None and float(row.get("best_validation_distance") or "nan") >= walk:
            walked_steps, walked_wall = steps, round(wall, 1)
    return {"steps": steps, "wall": wall, "walked_at": walked_wall, "walked_at_steps": walked_steps}


def recount_work(trainer: "Trainer", rows: list[dict[str, str]], walk: float) -> None:
    """Set the run's work counters from its metrics.csv ``rows``, the record they summarise: the environment steps
    of every row, and those spent when the held-out record first reached ``walk``, after the work of the stages the
    run counted first (``Trainer.count_stage``). A checkpoint from before the counters existed restores them as 0
    and a resumed run would count on from there, so a run trained across that change would report a fraction of
    its work. Kept as restored when the file does not hold exactly the rows the checkpoint accounts for (deleted or
    edited by hand)."""
    if len(rows) != trainer.rows_written:
        return
    try:
        work = count_rows(rows, walk)
    except ValueError:
        return
    before, walked = 0, None
    for stage in trainer.stages.values():  # the stages' work comes first, in the order they were counted
        if walked is None and stage["walked_at_steps"] is not None:
            walked = before + stage["walked_at_steps"]
        before += stage["steps"]
    if walked is None and work["walked_at_steps"] is not None:
        walked = before + work["walked_at_steps"]
    trainer.work_steps, trainer.walked_at_steps = before + work["steps"], walked
