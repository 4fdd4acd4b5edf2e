"""Top-down pictures of the one-shot striker, drawn from the MuJoCo model with matplotlib.

The task is planar, so a schematic top view shows everything a reader needs
(thesis Fig. 3.4): walls, links, fingertip, puck and the puck's path. It needs
no OpenGL context, so it works on headless machines and in the book build.
"""

from __future__ import annotations

import numpy as np

from ..plotting import draw_to_array

__all__ = ["draw_striker", "render_striker"]


def _draw_geoms(ax, striker, alpha: float = 1.0, arm_only: bool = False) -> None:
    import matplotlib.patches as mpatches

    model, data = striker.model, striker.data
    for g in range(model.ngeom):
        name = model.geom(g).name
        if name == "table" or (arm_only and not (name.startswith("link") or name == "fingertip")):
            continue
        rgba = model.geom_rgba[g].copy()
        rgba[3] *= alpha
        pos = data.geom_xpos[g]
        size = model.geom_size[g]
        if model.geom_type[g] == 3:  # capsule: a thick segment along its local z axis
            axis = data.geom_xmat[g].reshape(3, 3)[:, 2]
            a, b = pos - axis * size[1], pos + axis * size[1]
            ax.add_line(_thick_line(ax, a, b, 2 * size[0], rgba))
        elif model.geom_type[g] == 2:  # sphere
            ax.add_patch(mpatches.Circle(pos[:2], size[0], color=rgba, zorder=3))


def _thick_line(ax, a, b, width, rgba):
    from matplotlib.lines import Line2D

    # line width in points that matches ``width`` metres in data units
    fig = ax.figure
    x0, x1 = ax.get_xlim()
    points_per_metre = fig.get_size_inches()[0] * ax.get_position().width * 72.0 / (x1 - x0)
    return Line2D([a[0], b[0]], [a[1], b[1]], lw=max(width * points_per_metre, 1.0), color=rgba,
                  solid_capstyle="round", zorder=2)


def draw_striker(ax, striker, displacement=None, puck_path=None, targets=None, ghost_steps: int = 0) -> None:
    """Draw the arena on ``ax``: the arm in its start pose (or at ``start + displacement``),
    optionally the puck's path ``(t, 2)`` and test ``targets`` ``(T, 2)`` as (angle deg, distance cm)."""
    ax.set_xlim(-0.32, 0.32)
    ax.set_ylim(-0.3, 0.34)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    ax.grid(False)
    striker._reset()
    if displacement is not None and ghost_steps:
        import mujoco

        for frac in np.linspace(0.0, 1.0, ghost_steps)[:-1]:
            striker.data.qpos[: striker.n_links] = striker.start_pose + frac * np.asarray(displacement)
            mujoco.mj_forward(striker.model, striker.data)
            _draw_geoms(ax, striker, alpha=0.15, arm_only=True)
    if displacement is not None:
        import mujoco

        striker.data.qpos[: striker.n_links] = striker.start_pose + np.asarray(displacement)
        mujoco.mj_forward(striker.model, striker.data)
    _draw_geoms(ax, striker)
    if puck_path is not None and len(puck_path):
        p = np.asarray(puck_path)
        ax.plot(p[:, 0], p[:, 1], color="#0072B2", lw=1.2, ls="--", zorder=4)
        ax.plot(p[-1, 0], p[-1, 1], "o", mfc="none", mec="#0072B2", ms=8, zorder=4)
    if targets is not None:
        t = np.asarray(targets, dtype=np.float64)
        a = np.radians(t[:, 0])
        ax.plot(-t[:, 1] / 100 * np.sin(a), t[:, 1] / 100 * np.cos(a), ".", color="#009E73", ms=3, zorder=1)


def render_striker(striker, width: int = 320, height: int = 320) -> np.ndarray:
    """An ``(height, width, 3)`` uint8 top view of the striker in its current start pose."""
    return draw_to_array(lambda ax: draw_striker(ax, striker), width, height)
