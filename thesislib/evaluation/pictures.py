"""Pictures of the chapter 4-5 environments: single frames and rollout strips (thesis Fig. 5.2).

What an environment offers decides how it is drawn (the optional picture part
of :mod:`thesislib.envs.protocol`), never its class name:

* ``render_rgb(width, height) -> (H, W, 3) uint8``: the environment draws itself
  (the Panda scene, through PyBullet's software renderer, TinyRenderer);
* a Box2D ``world``: drawn with matplotlib from the bodies' fixtures, inside
  ``view_limits()`` (or the bodies' bounding box), with the bodies the
  environment lists in ``highlighted_bodies()`` (a ball, a puck) in orange.

Neither needs a display or OpenGL, so the book renders them on a headless build machine.

* :func:`render_frame` ``(env) -> (H, W, 3) uint8``: the current state.
* :func:`rollout_frames` runs one policy and keeps a frame every few steps;
  :func:`episode_frames` keeps a given number, spread over its whole episode.
* :func:`draw_strip` lays frames side by side.
"""

from __future__ import annotations

import numpy as np

from ..envs.registry import env_info, make_env
from ..plotting import draw_to_array
from .rollout import rollout

__all__ = ["render_frame", "rollout_frames", "episode_frames", "draw_strip"]


def _box2d_axes_limits(env, view=None):
    if view is not None:
        return view
    if hasattr(env, "view_limits"):
        return env.view_limits()
    points = np.array([body.position for body in env.world.bodies]).reshape(-1, 2)
    lo, hi = points.min(axis=0) - 1.0, points.max(axis=0) + 1.0
    return (lo[0], hi[0]), (lo[1], hi[1])


def _draw_box2d(ax, env, view=None) -> None:
    from matplotlib.patches import Circle, Polygon

    (x0, x1), (y0, y1) = _box2d_axes_limits(env, view)
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal")
    ax.axis("off")
    palette = {"ground": "#7fbf7f", "static": "#333333", "dynamic": "#6b4fb3", "ball": "#E69F00"}
    highlighted = env.highlighted_bodies() if hasattr(env, "highlighted_bodies") else ()
    for body in env.world.bodies:
        ball = any(body == h for h in highlighted)  # pybox2d hands out a new proxy per access: compare, not "is"
        colour = palette["ball"] if ball else (palette["dynamic"] if body.type == 2 else palette["static"])
        for fixture in body.fixtures:
            shape = fixture.shape
            kind = type(shape).__name__
            if kind == "b2CircleShape":
                ax.add_patch(Circle(body.transform * shape.pos, shape.radius, color=colour, zorder=3))
            elif kind == "b2PolygonShape":
                ax.add_patch(Polygon([body.transform * v for v in shape.vertices], closed=True, color=colour,
                                     zorder=2))
            elif kind == "b2EdgeShape":
                a, b = (body.transform * v for v in shape.vertices)
                ax.fill([a[0], b[0], b[0], a[0]], [a[1], b[1], -10, -10], color=palette["ground"], lw=0, zorder=1)


def render_frame(env, width: int = 320, height: int = 240, view=None) -> np.ndarray:
    """The environment's current state as an ``(height, width, 3)`` uint8 image (see the module docstring);
    ``view``: ``((x0, x1), (y0, y1))`` of a Box2D world to show instead of its ``view_limits()``."""
    if callable(getattr(env, "render_rgb", None)):
        return env.render_rgb(width, height)
    if getattr(env, "world", None) is None:
        raise TypeError(f"{type(env).__name__} cannot be drawn: give it a render_rgb(width, height) method "
                        "returning an (height, width, 3) uint8 image, or a Box2D world")
    return draw_to_array(lambda ax: _draw_box2d(ax, env, view), width, height)


def rollout_frames(name: str, params, every: int = 20, max_frames: int = 8, width: int = 320, height: int = 240,
                   view=None):
    """Run the policy ``params`` on environment ``name``; return ``(frames, evaluation)``.

    A frame is kept at the start and every ``every`` steps, at most ``max_frames``.
    """
    info = env_info(name)
    env = make_env(name)
    frames = []
    original_step = env.step

    def step(action):
        out = original_step(action)
        inside_reset = getattr(env, "resetting", False) or env.steps <= 0
        if not inside_reset and env.steps % every == 0 and len(frames) < max_frames:
            frames.append(render_frame(env, width, height, view))
        return out

    env.step = step
    env.reset()
    frames.append(render_frame(env, width, height, view))
    evaluation = rollout(env, info, info.policy.check(params))
    return frames, evaluation


def episode_frames(name: str, params, n_frames: int = 5, width: int = 200, height: int = 130, view=None):
    """Run the policy ``params`` on ``name`` twice: once for its episode's length, then keeping ``n_frames``
    frames spread over that episode (the first at the start); returns ``(frames, evaluation)``.
    Episodes are deterministic, so both runs are the same episode."""
    if isinstance(n_frames, bool) or not isinstance(n_frames, int) or n_frames < 2:
        raise ValueError(f"n_frames must be an integer of at least 2; got {n_frames!r}")
    info = env_info(name)
    length = rollout(make_env(name), info, info.policy.check(params)).length
    every = max(1, int(length) // (n_frames - 1))
    return rollout_frames(name, params, every=every, max_frames=n_frames, width=width, height=height, view=view)


def draw_strip(ax, frames, title: str = "", vertical: bool = False) -> None:
    """Show ``frames`` side by side on one axis (``vertical``: one above the other, for wide frames such
    as the Kicker's), with a white line between two frames."""
    frames = list(frames)
    axis = 0 if vertical else 1
    gap = np.full((2, *frames[0].shape[1:]) if vertical else (frames[0].shape[0], 2, frames[0].shape[2]), 255,
                  dtype=frames[0].dtype)
    ax.imshow(np.concatenate([x for f in frames for x in (f, gap)][:-1], axis=axis))
    ax.set_title(title)
    ax.axis("off")
