"""The walker's body: one rigid hull with leg pairs spread along it.

Pair 0 sits at the hull's origin and carries BipedalWalker-v3's hull polygon, so
``legs=2`` *is* the stock biped. Each further pair adds a rectangular hull
segment of the same mass behind the previous one, with the stock leg pair at its
hip station. Every pair therefore carries the load of one stock biped hull with
stock motors (80 N·m), and the whole body grows linearly with the leg count.

A rigid hull was chosen over a chain of passive segments: the terrain
generator's height is mean-reverting to within a few tenths of a metre, which
the legs absorb, and a rigid hull keeps the hull observation (angle, velocity)
meaning the same thing for every leg count.
"""

from __future__ import annotations

from dataclasses import dataclass

from Box2D.b2 import fixtureDef, polygonShape, revoluteJointDef

from .terrain import SCALE

MOTORS_TORQUE = 80
SPEED_HIP = 4
SPEED_KNEE = 6
INITIAL_RANDOM = 5
HULL_POLY = [(-30, +9), (+6, +9), (+34, +1), (+34, -8), (-30, -8)]
LEG_DOWN = -8 / SCALE
LEG_W, LEG_H = 8 / SCALE, 34 / SCALE
PAIR_SPACING_PX = 32
"""Distance between hip stations, in the stock env's pixel units (1.07 m)."""


def _polygon_area(poly: list[tuple[float, float]]) -> float:
    return 0.5 * abs(sum(x0 * y1 - x1 * y0 for (x0, y0), (x1, y1) in zip(poly, poly[1:] + poly[:1])))


_SEGMENT_POLY = [(-30, +9), (-30 + PAIR_SPACING_PX, +9), (-30 + PAIR_SPACING_PX, -8), (-30, -8)]
_SEGMENT_DENSITY = 5.0 * _polygon_area(HULL_POLY) / _polygon_area(_SEGMENT_POLY)

HULL_FD = fixtureDef(
    shape=polygonShape(vertices=[(x / SCALE, y / SCALE) for x, y in HULL_POLY]),
    density=5.0, friction=0.1, categoryBits=0x0020, maskBits=0x001, restitution=0.0)
LEG_FD = fixtureDef(
    shape=polygonShape(box=(LEG_W / 2, LEG_H / 2)),
    density=1.0, restitution=0.0, categoryBits=0x0020, maskBits=0x001)
LOWER_FD = fixtureDef(
    shape=polygonShape(box=(0.8 * LEG_W / 2, LEG_H / 2)),
    density=1.0, restitution=0.0, categoryBits=0x0020, maskBits=0x001)


def segment_fixture(pair: int) -> fixtureDef:
    """Hull segment of leg pair ``pair`` >= 1, in hull coordinates."""
    dx = -pair * PAIR_SPACING_PX
    return fixtureDef(
        shape=polygonShape(vertices=[((x + dx) / SCALE, y / SCALE) for x, y in _SEGMENT_POLY]),
        density=_SEGMENT_DENSITY, friction=0.1, categoryBits=0x0020, maskBits=0x001, restitution=0.0)


def body_length(legs: int) -> float:
    """Hull length behind the front hip station, in metres."""
    return (legs // 2 - 1) * PAIR_SPACING_PX / SCALE


@dataclass
class Body:
    """Box2D handles of one walker, ordered as the action and observation are."""

    hull: object
    legs: list       # [upper_0, lower_0, upper_1, lower_1, ...]
    joints: list     # [hip_0, knee_0, hip_1, knee_1, ...]


HULL_TAG = -1
"""``userData`` of the hull; a lower leg's ``userData`` is its leg index."""


def build_body(world, legs: int, init_x: float, init_y: float, push: float) -> Body:
    """Create the walker in ``world`` in the stock creation order (physics depends on it)."""
    hull = world.CreateDynamicBody(position=(init_x, init_y), fixtures=HULL_FD)
    for pair in range(1, legs // 2):
        hull.CreateFixture(segment_fixture(pair))
    hull.userData = HULL_TAG
    hull.ApplyForceToCenter((push * (legs // 2), 0), True)
    bodies, joints = [], []
    for pair in range(legs // 2):
        hip_x = -pair * PAIR_SPACING_PX / SCALE
        for side in (-1, +1):
            upper = world.CreateDynamicBody(
                position=(init_x + hip_x, init_y - LEG_H / 2 - LEG_DOWN), angle=side * 0.05, fixtures=LEG_FD)
            joints.append(world.CreateJoint(revoluteJointDef(
                bodyA=hull, bodyB=upper, localAnchorA=(hip_x, LEG_DOWN), localAnchorB=(0, LEG_H / 2),
                enableMotor=True, enableLimit=True, maxMotorTorque=MOTORS_TORQUE, motorSpeed=side,
                lowerAngle=-0.8, upperAngle=1.1)))
            bodies.append(upper)
            lower = world.CreateDynamicBody(
                position=(init_x + hip_x, init_y - LEG_H * 3 / 2 - LEG_DOWN), angle=side * 0.05, fixtures=LOWER_FD)
            joints.append(world.CreateJoint(revoluteJointDef(
                bodyA=upper, bodyB=lower, localAnchorA=(0, -LEG_H / 2), localAnchorB=(0, LEG_H / 2),
                enableMotor=True, enableLimit=True, maxMotorTorque=MOTORS_TORQUE, motorSpeed=1,
                lowerAngle=-1.6, upperAngle=-0.1)))
            lower.userData = len(bodies) // 2
            bodies.append(lower)
    return Body(hull, bodies, joints)
