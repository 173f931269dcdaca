"""Terrain generation and the lidar, shared by every leg count.

The terrain generator draws its random numbers in exactly the order of
gymnasium's BipedalWalker-v3 (normal, non-hardcore mode) so that ``legs=2``
reproduces that environment; longer bodies only get a longer flat start pad.

The lidar is computed here in numpy instead of with ten ``world.RayCast`` calls
and their Python callbacks (which cost about a third of a stock env step). The
terrain is static and the lidar only ever reports terrain fixtures, so a ray
cast against the terrain polyline is all it needs. The arithmetic mirrors
Box2D 2.3's ``b2EdgeShape::RayCast`` operation by operation in float32, so the
readings are bit-identical to the stock lidar (``tests/test_env_equivalence.py``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

SCALE = 30.0
VIEWPORT_W = 600
VIEWPORT_H = 400
TERRAIN_STEP = 14 / SCALE
TERRAIN_LENGTH = 200
TERRAIN_HEIGHT = VIEWPORT_H / SCALE / 4
TERRAIN_GRASS = 10
TERRAIN_STARTPAD = 20
FRICTION = 2.5
LIDAR_RANGE = 160 / SCALE
LIDAR_RAYS = 10
_LIDAR_ANGLES = [1.5 * i / 10.0 for i in range(LIDAR_RAYS)]
# Offsets in float64, as BipedalWalker-v3 computes them, before Box2D rounds the end point to float32.
LIDAR_DX = np.array([math.sin(a) * LIDAR_RANGE for a in _LIDAR_ANGLES])
LIDAR_DY = np.array([-math.cos(a) * LIDAR_RANGE for a in _LIDAR_ANGLES])
LIDAR_D = np.stack([LIDAR_DX, LIDAR_DY])


@dataclass
class Terrain:
    """A generated ground polyline plus the per-edge constants the lidar needs."""

    x: list[float]
    y: list[float]
    clouds: list[tuple[list[tuple[float, float]], float, float]]
    grass: "_Grass | None" = None  # the generator's state at the last point, to extend the runway

    def __post_init__(self) -> None:
        self._precompute()

    def extend(self, rng: np.random.Generator, steps: int) -> None:
        """Continue the grass ``steps`` further, drawing from ``rng`` (after the stock draws)."""
        if steps <= 0:
            return
        xs, ys = self.grass.run(rng, steps)
        self.x += xs
        self.y += ys
        self._precompute()

    def _precompute(self) -> None:
        f32 = np.float32
        vx = np.asarray(self.x, dtype=f32)
        vy = np.asarray(self.y, dtype=f32)
        self.v1x, self.v1y = vx[:-1], vy[:-1]
        self.ex = vx[1:] - self.v1x
        self.ey = vy[1:] - self.v1y
        inv_len = f32(1.0) / np.sqrt(self.ex * self.ex + self.ey * self.ey)
        self.nx = self.ey * inv_len
        self.ny = -self.ex * inv_len
        self.rr = self.ex * self.ex + self.ey * self.ey
        # (x, y) stacked on axis 0: one numpy call does both coordinates (calls, not flops, are the cost)
        self.v1 = np.stack([self.v1x, self.v1y])
        self.n = np.stack([self.nx, self.ny])
        self.e = np.stack([self.ex, self.ey])

    @property
    def edges(self) -> int:
        return len(self.x) - 1

    def lidar(self, px: float, py: float) -> list[float]:
        """Fraction of LIDAR_RANGE to the first terrain hit of each ray, 1.0 for none."""
        f32 = np.float32
        # Rays reach at most LIDAR_RANGE ahead; the two extra edges are a margin, never a miss.
        lo = max(int(px / TERRAIN_STEP) - 2, 0)
        hi = min(int((px + LIDAR_RANGE) / TERRAIN_STEP) + 3, self.edges)
        if hi <= lo:
            return [1.0] * LIDAR_RAYS
        p64 = np.array([[px], [py]])
        p1 = p64.astype(f32)                                                      # (2, 1)
        d = (p64 + LIDAR_D).astype(f32) - p1                                      # (2, rays)
        v1, nrm, e = self.v1[:, lo:hi], self.n[:, lo:hi], self.e[:, lo:hi]        # (2, edges)
        # Box2D's b2EdgeShape::RayCast in float32, operation for operation, x and y stacked on axis 0
        # (numpy calls, not flops, are the cost here): a[0] + a[1] is Box2D's b2Dot.
        nv = nrm * (v1 - p1)
        numerator = nv[0] + nv[1]                                                 # (edges,)
        nd = nrm[:, None, :] * d[:, :, None]
        denominator = nd[0] + nd[1]                                               # (rays, edges)
        with np.errstate(divide="ignore", invalid="ignore"):
            t = numerator / denominator
            qe = (p1[:, :, None] + t * d[:, :, None] - v1[:, None, :]) * e[:, None, :]
            s = (qe[0] + qe[1]) / self.rr[lo:hi]
        # Box2D first rejects denominator == 0; t is then ±inf or NaN and fails 0 <= t <= 1 anyway
        miss = ~((t >= 0) & (t <= 1) & (s >= 0) & (s <= 1))
        np.copyto(t, f32(1.0), where=miss)
        frac = t.min(axis=1)
        return frac.tolist()


@dataclass
class _Grass:
    """BipedalWalker-v3's grass random walk, resumable: a runway can be continued later."""

    startpad: int
    i: int = 0
    velocity: float = 0.0
    y: float = TERRAIN_HEIGHT
    counter: int = 0
    oneshot: bool = False

    def run(self, rng: np.random.Generator, steps: int) -> tuple[list[float], list[float]]:
        xs: list[float] = []
        ys: list[float] = []
        for _ in range(steps):
            i = self.i
            xs.append(float(i * TERRAIN_STEP))
            if not self.oneshot:
                self.velocity = 0.8 * self.velocity + 0.01 * np.sign(TERRAIN_HEIGHT - self.y)
                if i > self.startpad:
                    self.velocity += rng.uniform(-1, 1) / SCALE
                self.y += self.velocity
            self.oneshot = False
            ys.append(float(self.y))
            self.counter -= 1
            if self.counter == 0:
                self.counter = rng.integers(TERRAIN_GRASS // 2, TERRAIN_GRASS)
                self.oneshot = True
            self.i += 1
        return xs, ys


def generate_terrain(rng: np.random.Generator, length: int = TERRAIN_LENGTH,
                     startpad: int = TERRAIN_STARTPAD) -> Terrain:
    """Grass terrain and clouds, drawing from ``rng`` in BipedalWalker-v3's order.

    At the stock length and start pad this is exactly the stock terrain. Every time
    the grass counter runs out, the stock code spends one step in a "oneshot"
    state in which the height does not change; that quirk is kept on purpose.
    """
    grass = _Grass(startpad=startpad, counter=startpad)
    xs, ys = grass.run(rng, length)
    clouds = []
    for _ in range(TERRAIN_LENGTH // 20):
        cx = rng.uniform(0, length) * TERRAIN_STEP
        cy = VIEWPORT_H / SCALE * 3 / 4
        poly = [
            (cx + 15 * TERRAIN_STEP * math.sin(3.14 * 2 * a / 5) + rng.uniform(0, 5 * TERRAIN_STEP),
             cy + 5 * TERRAIN_STEP * math.cos(3.14 * 2 * a / 5) + rng.uniform(0, 5 * TERRAIN_STEP))
            for a in range(5)
        ]
        clouds.append((poly, min(p[0] for p in poly), max(p[0] for p in poly)))
    return Terrain(xs, ys, clouds, grass)
