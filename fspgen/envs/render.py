"""Software rendering of a MultiLegWalker with Pillow (no display, no pygame).

The viewport follows the front of the walker and widens with the body so that
every leg is on the picture.
"""

from __future__ import annotations

import io

import numpy as np
from PIL import Image, ImageDraw

from . import terrain as T
from .body import body_length
from ..writing import write_output_file

PIXELS_PER_M = T.SCALE
HEIGHT_PX = T.VIEWPORT_H
SKY = (215, 215, 255)
GROUND = (102, 153, 76)
GRASS = (76, 230, 76)
HULL = (127, 51, 229)
HULL_EDGE = (76, 76, 127)
LEG_COLORS = ((178, 101, 152), (128, 51, 102))


def view_width(legs: int) -> float:
    """Width of the view in metres: the stock 20 m, or the whole body plus margins."""
    return max(T.VIEWPORT_W / T.SCALE, body_length(legs) + 12.0)


def _viewport(env) -> tuple[float, float]:
    """Left edge and width of the view in metres."""
    width = view_width(env.legs)
    front = env.body.hull.position[0]
    return front + 8.0 - width, width


def draw(env) -> np.ndarray:
    """An (H, W, 3) uint8 frame of the walker, its terrain and the clouds (the lidar rays are not drawn)."""
    left, width = _viewport(env)
    scale = PIXELS_PER_M if width * PIXELS_PER_M <= 1600 else 1600 / width
    w_px, h_px = int(round(width * scale)), int(round(HEIGHT_PX / PIXELS_PER_M * scale))
    img = Image.new("RGB", (w_px, h_px), SKY)
    pen = ImageDraw.Draw(img)

    def px(x: float, y: float) -> tuple[float, float]:
        return ((x - left) * scale, h_px - y * scale)

    for poly, x1, x2 in env.terrain.clouds:
        pen.polygon([px(x, y) for x, y in poly], fill=(255, 255, 255))
    xs, ys = env.terrain.x, env.terrain.y
    for i in range(len(xs) - 1):
        if xs[i + 1] < left or xs[i] > left + width:
            continue
        pen.polygon([px(xs[i], ys[i]), px(xs[i + 1], ys[i + 1]), px(xs[i + 1], 0), px(xs[i], 0)], fill=GROUND)
        pen.line([px(xs[i], ys[i]), px(xs[i + 1], ys[i + 1])], fill=GRASS, width=2)

    hull = env.body.hull
    for k, body in enumerate(env.body.legs):
        color = LEG_COLORS[(k // 2) % 2]
        for fixture in body.fixtures:
            pen.polygon([px(*(body.transform * v)) for v in fixture.shape.vertices], fill=color, outline=(40, 40, 40))
    for fixture in hull.fixtures:
        pen.polygon([px(*(hull.transform * v)) for v in fixture.shape.vertices], fill=HULL, outline=HULL_EDGE)
    return np.asarray(img, dtype=np.uint8)


def save_gif(frames: list[np.ndarray], path: str, fps: int = 25) -> None:
    """Write frames as an animated GIF (Pillow only), whole or not at all (``writing.write_output_file``)."""
    images = [Image.fromarray(f) for f in frames]
    buffer = io.BytesIO()
    images[0].save(buffer, format="GIF", save_all=True, append_images=images[1:], duration=int(1000 / fps), loop=0)
    write_output_file(path, buffer.getvalue(), ".gif")
