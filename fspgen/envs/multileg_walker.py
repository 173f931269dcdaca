"""``fspgen/MultiLegWalker-v0``: BipedalWalker-v3 generalised to 2…128 legs.

The observation and action layout (DESIGN.md contract 1) and the clock are those of
``fspgen.spec``: clock, hull (stock scaling), one 5-value block per leg, 10 lidar
fractions; actions ``[hip_0, knee_0, hip_1, ...]`` in [-1, 1].

With ``legs=2`` every quantity except the clock is computed with the stock
expressions, in the stock order, on a world built and destroyed in the stock
order, so it equals gymnasium's BipedalWalker-v3 bit for bit.

Version history
---------------
* v0: BipedalWalker-v3's body, terrain, reward and lidar for 2…128 legs; clock input at
  ``obs[0]``; per-pair torque cost option; runway extended 3x from 4 legs on; fresh Box2D
  world per reset optional (``fresh_world``).
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
from Box2D import b2World
from Box2D.b2 import contactListener, edgeShape, fixtureDef
from gymnasium import spaces

from .. import spec
from ..errors import FspgenError
from ..spec import DEFAULT_PERIOD, FALL_REWARD, FILE_TORQUE_COST, TORQUE_COSTS, check_legs
from . import terrain as T
from .body import HULL_TAG, INITIAL_RANDOM, LEG_H, MOTORS_TORQUE, SPEED_HIP, SPEED_KNEE, body_length, build_body

FPS = 50
RUNWAY_MARGIN = 40  # terrain steps (18.7 m) ahead of the hull by which the runway extension must exist


class _Contacts(contactListener):
    """Hull contact ends the episode; lower legs flag ground contact (stock semantics)."""

    def __init__(self, env: "MultiLegWalker") -> None:
        contactListener.__init__(self)
        self.env = env

    def BeginContact(self, contact) -> None:  # noqa: N802 (Box2D's name)
        for tag in (contact.fixtureA.body.userData, contact.fixtureB.body.userData):
            if tag == HULL_TAG:
                self.env.game_over = True
            elif tag is not None:
                self.env.ground_contact[tag] = 1.0

    def EndContact(self, contact) -> None:  # noqa: N802
        for tag in (contact.fixtureA.body.userData, contact.fixtureB.body.userData):
            if tag is not None and tag != HULL_TAG:
                self.env.ground_contact[tag] = 0.0


class MultiLegWalker(gym.Env):
    """An N-legged Box2D walker whose 2-leg member is BipedalWalker-v3.

    Args:
        legs: even number of legs, 2…128.
        period: clock period in steps (omega = 2*pi/period).
        torque_cost: "sum" charges the stock torque cost for every joint (paper
            eq. 17); "per_pair" divides it by the number of leg pairs so that the
            cost of moving stays comparable to the reward for progress on large
            walkers. Both are identical at legs=2.
        render_mode: None or "rgb_array".
        fresh_world: build a new Box2D world at every reset. The stock env reuses one
            world, and Box2D's broad-phase keeps traces of earlier episodes (proxy
            reuse changes the contact order), so an episode's outcome depends slightly
            on what ran before it (gymnasium's ``check_env`` catches it at 32 and 128
            legs). Default (None): a fresh world for every leg count but 2, where the
            stock env's reuse is kept so that legs=2 stays BipedalWalker-v3 episode after
            episode. The evaluator always sets it: outcomes there must be a function of
            (policy, seed) alone.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": FPS}

    def __init__(self, legs: int = 2, period: int = DEFAULT_PERIOD, torque_cost: str = FILE_TORQUE_COST,
                 render_mode: str | None = None, fresh_world: bool | None = None) -> None:
        self.legs = check_legs(legs)
        if torque_cost not in TORQUE_COSTS:
            raise FspgenError(f"torque_cost must be one of {TORQUE_COSTS}, got {torque_cost!r}")
        if render_mode not in (None, "rgb_array"):
            raise FspgenError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self.period = spec.check_period(period)
        self.omega = spec.omega(self.period)
        self.torque_cost = torque_cost
        self.render_mode = render_mode
        self.fresh_world = self.legs != 2 if fresh_world is None else bool(fresh_world)
        self.obs_dim = spec.obs_dim(self.legs)
        self.act_dim = spec.act_dim(self.legs)
        pairs = self.legs // 2
        self._cost_scale = 0.00035 * MOTORS_TORQUE / (pairs if torque_cost == "per_pair" else 1)
        # Longer bodies need a longer flat start pad behind the front legs, same runway ahead.
        extra = math.ceil(body_length(self.legs) / T.TERRAIN_STEP)
        self.terrain_length = T.TERRAIN_LENGTH + extra
        self.startpad = T.TERRAIN_STARTPAD + extra
        self.init_x = T.TERRAIN_STEP * (T.TERRAIN_STARTPAD / 2 + extra)
        self.init_y = T.TERRAIN_HEIGHT + 2 * LEG_H
        # More legs walk faster (16 legs reach the stock course's end, 84 m, in 941 steps), so from 4
        # legs on the runway is 3x the stock one. The extension is drawn after the stock draws
        # (terrain, clouds, push), so everything the stock-length course decides stays as it was.
        self.runway_extension = 0 if self.legs == 2 else 2 * T.TERRAIN_LENGTH
        self.finish_x = (self.terrain_length + self.runway_extension - T.TERRAIN_GRASS) * T.TERRAIN_STEP

        inf = np.inf
        # clock in [-1, 1], hull unbounded, per leg 4 unbounded joint values and a 0/1 contact, lidar in [0, 1]
        leg_low, leg_high = [-inf] * (spec.LEG_DIM - 1) + [0.0], [inf] * (spec.LEG_DIM - 1) + [1.0]
        low = np.array([-1.0] + [-inf] * spec.HULL_DIM + leg_low * self.legs + [0.0] * spec.LIDAR_DIM, np.float32)
        high = np.array([1.0] + [inf] * spec.HULL_DIM + leg_high * self.legs + [1.0] * spec.LIDAR_DIM, np.float32)
        self.observation_space = spaces.Box(low, high, dtype=np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, (self.act_dim,), dtype=np.float32)
        self._speed_scale = np.tile([SPEED_HIP, SPEED_KNEE], self.legs).astype(np.float64)

        self.world = b2World()
        self._terrain_bodies: list = []
        self._fd_edge = fixtureDef(shape=edgeShape(vertices=[(0, 0), (1, 1)]), friction=T.FRICTION,
                                   categoryBits=0x0001)
        self.body = None
        self.terrain: T.Terrain | None = None
        self.t = 0
        self.ground_contact = np.zeros(self.legs)
        self.game_over = False
        self.fell = False  # this episode ended with the fall reward (hull touched ground or left the start)

    # -- life cycle -------------------------------------------------------------------------------
    def _destroy(self) -> None:
        """Tear the world down in the stock order (it decides Box2D's proxy reuse)."""
        if not self._terrain_bodies:
            return
        self.world.contactListener = None
        for body in self._terrain_bodies:
            self.world.DestroyBody(body)
        self._terrain_bodies = []
        self.world.DestroyBody(self.body.hull)
        for body in self.body.legs:
            self.world.DestroyBody(body)
        self.body = None

    def _build_terrain(self) -> None:
        self.terrain = T.generate_terrain(self.np_random, self.terrain_length, self.startpad)
        self._terrain_bodies = []
        self._add_terrain_bodies(0)

    def _add_terrain_bodies(self, first_edge: int) -> None:
        xs, ys = self.terrain.x, self.terrain.y
        bodies = []
        for i in range(first_edge, len(xs) - 1):
            self._fd_edge.shape.vertices = [(xs[i], ys[i]), (xs[i + 1], ys[i + 1])]
            bodies.append(self.world.CreateStaticBody(fixtures=self._fd_edge))
        bodies.reverse()
        self._terrain_bodies = bodies + self._terrain_bodies  # destroyed last-built first, as the stock env does

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        if self.fresh_world:
            self.world.contactListener = None
            self.world, self._terrain_bodies, self.body = b2World(), [], None
        else:
            self._destroy()
        self._listener = _Contacts(self)
        self.world.contactListener = self._listener
        self.game_over = False
        self.fell = False  # this episode ended with the fall reward (hull touched ground or left the start)
        self.ground_contact = np.zeros(self.legs)
        self._prev_shaping = None
        self._build_terrain()
        push = self.np_random.uniform(-INITIAL_RANDOM, INITIAL_RANDOM)
        self._edges_built = self.terrain.edges
        # Heights now (the draws must not depend on the trajectory); Box2D bodies only once the walker
        # comes within RUNWAY_MARGIN of them: ~6 ms of body creation per reset that most episodes
        # never reach. Building them late is deterministic too: it happens at the same step every time.
        self.terrain.extend(self.np_random, self.runway_extension)
        self.body = build_body(self.world, self.legs, self.init_x, self.init_y, push)
        self._hull = self.body.hull
        self._joints = self.body.joints
        self.t = 0
        obs = self._advance(np.zeros(self.act_dim))[0]
        return obs, {"distance": self.distance}

    # -- dynamics ---------------------------------------------------------------------------------
    @property
    def distance(self) -> float:
        """Hull x now minus hull x at reset, in metres (the paper's distance traversed)."""
        return self._hull.position[0] - self.init_x

    def step(self, action):
        if self.body is None:
            raise FspgenError("call reset() before step()")
        self.t += 1
        obs, reward, terminated = self._advance(action)
        return obs, reward, terminated, False, {"distance": self.distance}

    def _checked_action(self, action) -> np.ndarray:
        """The action as a float array of the right shape; NaN refused (Box2D would integrate it into every
        body's position; an infinity saturates, a NaN has no sign)."""
        a = np.asarray(action)
        if a.shape != (self.act_dim,):
            raise FspgenError(f"action must have shape ({self.act_dim},), got {a.shape}")
        if a.dtype not in (np.float32, np.float64):
            a = a.astype(np.float64)
        if np.isnan(a).any():
            raise FspgenError(f"action has NaN at {np.flatnonzero(np.isnan(a)).tolist()}: a controller must give "
                              "numbers (fspgen's policies map NaN to 0)")
        return a

    def _advance(self, action) -> tuple[np.ndarray, float, bool]:
        a = self._checked_action(action)
        magnitude = np.clip(np.abs(a), 0, 1)
        speeds = (self._speed_scale * np.sign(a)).tolist()
        torques = (MOTORS_TORQUE * magnitude).tolist()
        for joint, speed, torque in zip(self._joints, speeds, torques):
            joint.motorSpeed = speed
            joint.maxMotorTorque = torque
        if self._edges_built < self.terrain.edges and \
                self._hull.position[0] > (self._edges_built - RUNWAY_MARGIN) * T.TERRAIN_STEP:
            self._add_terrain_bodies(self._edges_built)
            self._edges_built = self.terrain.edges
        self.world.Step(1.0 / FPS, 6 * 30, 2 * 30)

        hull = self._hull
        pos = hull.position
        px, py = pos[0], pos[1]
        vel = hull.linearVelocity
        angle = hull.angle
        joints = self._joints
        n = self.legs
        obs = np.empty(self.obs_dim, dtype=np.float32)
        h = spec.HULL_START
        obs[spec.CLOCK] = spec.clock(self.t, self.period)
        obs[h] = angle
        obs[h + 1] = 2.0 * hull.angularVelocity / FPS
        obs[h + 2] = 0.3 * vel.x * (T.VIEWPORT_W / T.SCALE) / FPS
        obs[h + 3] = 0.3 * vel.y * (T.VIEWPORT_H / T.SCALE) / FPS
        lidar = spec.lidar_start(n)
        legs = obs[spec.LEGS_START:lidar].reshape(n, spec.LEG_DIM)
        angles = np.array([j.angle for j in joints]).reshape(n, spec.JOINTS_PER_LEG)
        rates = np.array([j.speed for j in joints]).reshape(n, spec.JOINTS_PER_LEG)
        legs[:, 0] = angles[:, 0]
        legs[:, 1] = rates[:, 0] / SPEED_HIP
        legs[:, 2] = angles[:, 1] + 1.0
        legs[:, 3] = rates[:, 1] / SPEED_KNEE
        legs[:, 4] = self.ground_contact
        obs[lidar:] = self.terrain.lidar(px, py)

        shaping = spec.PROGRESS_REWARD * px / T.SCALE
        shaping -= 5.0 * abs(angle)
        reward = 0.0 if self._prev_shaping is None else shaping - self._prev_shaping
        self._prev_shaping = shaping
        # The stock env subtracts each joint's cost one by one in the action's precision.
        costs = np.empty(self.act_dim + 1, dtype=np.result_type(a.dtype, magnitude.dtype))
        costs[0] = reward
        costs[1:] = self._cost_scale * magnitude
        reward = float(np.subtract.accumulate(costs)[-1])
        terminated = False
        if self.game_over or px < 0:
            reward = FALL_REWARD
            terminated = self.fell = True
        if px > self.finish_x:
            terminated = True
        return obs, reward, terminated

    # -- inspection -------------------------------------------------------------------------------
    def describe(self) -> dict[str, Any]:
        """Dimensions and body parameters, for ``fspgen env`` and policy provenance."""
        from .body import PAIR_SPACING_PX, _SEGMENT_DENSITY

        if self.body is None:
            self.reset(seed=0)
        hull = self._hull
        leg_mass = sum(b.mass for b in self.body.legs)
        return {
            "legs": self.legs, "obs_dim": self.obs_dim, "act_dim": self.act_dim,
            "period": self.period, "omega": self.omega, "torque_cost": self.torque_cost,
            "hull_mass_kg": round(hull.mass, 4), "leg_mass_kg": round(leg_mass, 4),
            "hull_length_m": round(body_length(self.legs) + 64 / T.SCALE, 4),
            "pair_spacing_m": round(PAIR_SPACING_PX / T.SCALE, 4),
            "segment_density": round(_SEGMENT_DENSITY, 4),
            "motor_torque": MOTORS_TORQUE, "terrain_steps": self.terrain_length + self.runway_extension,
            "terrain_length_m": round((self.terrain_length + self.runway_extension) * T.TERRAIN_STEP, 2),
            "finish_m_from_start": round(self.finish_x - self.init_x, 2),
        }

    def render(self):
        if self.render_mode != "rgb_array":
            gym.logger.warn("MultiLegWalker.render() needs render_mode='rgb_array'")
            return None
        from .render import draw

        return draw(self)

    def close(self) -> None:
        self._destroy()
