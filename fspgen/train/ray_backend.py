"""The joint evaluator on Ray: the same ``Backend.map`` as the process pool, across a cluster.

Each Ray actor is one long-lived worker process holding its environments (``evaluator._ENVS``)
between iterations, as a pool worker does; a batch is cut into chunks that go round-robin to the
actors and come back in order, so the results, and therefore the trained policy, are those of the
pool for the same seed. ``ray`` is an optional extra (``pip install "fspgen[ray]"``).
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import lru_cache

from ..errors import FspgenError
from .evaluator import Result, Task, run_task, share_anchor


def _ray():
    try:
        import ray
    except ImportError:
        raise FspgenError('--backend ray needs Ray: pip install "fspgen[ray]" (or pip install ray)') from None
    return ray


@lru_cache(maxsize=1)
def _actor_class():
    ray = _ray()

    @ray.remote(num_cpus=1)
    class EvalActor:
        def run(self, tasks: list[Task]) -> list[Result]:
            return [run_task(t) for t in tasks]

        def ping(self) -> bool:
            return True

        def share(self, key: str, text: str) -> bool:
            share_anchor(key, text)
            return True

    return EvalActor


def connect(address: str | None, num_cpus: int | None = None) -> bool:
    """Connect to (``address``: "auto" or HOST:PORT) or start (None) Ray; True if this call started it."""
    ray = _ray()
    if ray.is_initialized():
        return False
    try:
        if address:
            ray.init(address=address, log_to_driver=False, configure_logging=False)
        else:
            ray.init(num_cpus=num_cpus, log_to_driver=False, include_dashboard=False, configure_logging=False)
    except (ConnectionError, ValueError, RuntimeError) as err:
        raise FspgenError(f"--backend ray: cannot reach Ray at {address or 'a new local instance'} "
                          f"({str(err).splitlines()[0][:160]})") from None
    return True


class RayBackend:
    """``workers`` Ray actors (0: one per CPU of the cluster)."""

    def __init__(self, workers: int = 0, address: str | None = None) -> None:
        ray = _ray()
        self._started = connect(address, num_cpus=workers or None)
        self.workers = workers or max(1, int(ray.cluster_resources().get("CPU", 1)))
        self.actors = [_actor_class().remote() for _ in range(self.workers)]
        ray.get([a.ping.remote() for a in self.actors])

    def map(self, tasks: Sequence[Task]) -> list[Result]:
        ray = _ray()
        tasks = list(tasks)
        if not tasks:
            return []
        size = max(1, len(tasks) // (self.workers * 4))
        chunks = [tasks[k:k + size] for k in range(0, len(tasks), size)]
        futures = [self.actors[i % self.workers].run.remote(chunk) for i, chunk in enumerate(chunks)]
        return [r for part in ray.get(futures) for r in part]

    def share(self, key: str, text: str) -> None:
        """The anchor goes into the object store once; every actor reads it from there."""
        ray = _ray()
        ref = ray.put(text)
        ray.get([a.share.remote(key, ref) for a in self.actors])

    def close(self) -> None:
        ray = _ray()
        for actor in self.actors:
            ray.kill(actor)
        self.actors = []
        if self._started:
            ray.shutdown()
