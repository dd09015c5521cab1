"""Rendering of :class:`~regret_search_env.env.regret_search.RegretSearchEnv`.

* ``"ansi"``: a compact text view (one line per robot, the station's line, the metrics);
* ``"rgb_array"``: a matplotlib frame showing every region (expected local cost as shading,
  finalised cells, declared objects, true objects, each robot with its id) and a panel with
  the station's ordered line (each waiting robot's position and ``p_r``), with a legend and
  the step counter;
* ``"human"``: the same frame in a pygame window (the ``render`` extra).
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:  # pragma: no cover
    from regret_search_env.env.regret_search import RegretSearchEnv

_STATUS_CHAR = {0: "?", 1: "W", 2: "X", 3: "."}


def render_ansi(env: RegretSearchEnv) -> str:
    """Text view: per robot its cell, status and progress; the line; the metrics."""
    m = env.metrics()
    cfg = env.config
    lines = [
        f"step {env.step_count}/{cfg.max_steps}  found {m['objects_found_pct']:.0f}%  "
        f"false alarms {m['false_alarms']:.0f}  services {m['human_services']:.0f}  "
        f"avg line {m['avg_queue_length']:.2f}  cost {m['team_cost']:.1f}",
        "line: "
        + (
            " ".join(f"{i + 1}:r{r}(p={env.pending_p(r):.2f})" for i, r in enumerate(env.line))
            or "(empty)"
        ),
    ]
    for r in range(cfg.n_robots):
        row, col = env.robot_cell(r)
        status = _STATUS_CHAR[int(env.robot_status(r))]
        done = env.finalised_map(r).mean()
        lines.append(
            f"r{r:<3d}[{status}] at ({row:2d},{col:2d}) p={env.pending_p(r):.2f} "
            f"done {done:4.0%} declared {int(env.declared_map(r).sum())}"
        )
    lines.append("status: ? deciding, W waiting, X leaving the line, . finished")
    return "\n".join(lines)


def render_rgb(env: RegretSearchEnv, dpi: int = 80) -> NDArray[np.uint8]:
    """An ``(H, W, 3)`` ``uint8`` frame of the whole team and the station's line."""
    # Drawn on a Figure with an Agg canvas directly: no pyplot, no global backend switch
    # (which would break Jupyter's inline backend).
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    cfg = env.config
    rows, cols = cfg.layout
    fig = Figure(figsize=(2.2 * cols + 2.6, 2.2 * rows + 0.9), dpi=dpi)
    grid = fig.add_gridspec(rows, cols + 1, width_ratios=[1.0] * cols + [1.1])
    vmin = float(cfg.c_wrong)
    for r in range(cfg.n_robots):
        ax = fig.add_subplot(grid[r // cols, r % cols])
        cost = env.expected_cost_map(r)
        final = env.finalised_map(r)
        shaded = np.where(final, np.nan, cost)
        ax.imshow(shaded, cmap="magma", vmin=vmin, vmax=0.0, interpolation="nearest")
        fy, fx = np.nonzero(final)
        ax.scatter(fx, fy, marker="s", s=14, c="#9ecae1", linewidths=0)
        world = env.world
        assert world is not None
        oy, ox = np.nonzero(world.objects[r])
        ax.scatter(
            ox, oy, marker="o", s=10, facecolors="none", edgecolors="#31a354", linewidths=0.8
        )
        dy, dx = np.nonzero(env.declared_map(r))
        ax.scatter(dx, dy, marker="x", s=12, c="#e6550d", linewidths=0.8)
        path = np.asarray(env.robot_path(r))
        ax.plot(path[:, 1], path[:, 0], c="white", lw=0.6, alpha=0.6)
        cy, cx = env.robot_cell(r)
        ax.scatter([cx], [cy], marker="*", s=90, c="#3182bd", edgecolors="white", linewidths=0.6)
        pos = env.line.index(r) + 1 if r in env.line else 0
        title = f"robot {r}" + (f"  [line {pos}]" if pos else "")
        ax.set_title(title, fontsize=8)
        ax.set_xticks([])
        ax.set_yticks([])
    panel = fig.add_subplot(grid[:, cols])
    panel.set_axis_off()
    text = [f"step {env.step_count} / {cfg.max_steps}", "", "station line:"]
    if env.line:
        text += [
            f" {i + 1:>2}. robot {r:<3d} p={env.pending_p(r):.2f}" for i, r in enumerate(env.line)
        ]
    else:
        text.append("  (empty)")
    m = env.metrics()
    text += [
        "",
        f"found    {m['objects_found_pct']:5.1f} %",
        f"f.alarms {m['false_alarms']:5.0f}",
        f"services {m['human_services']:5.0f}",
        f"avg line {m['avg_queue_length']:5.2f}",
        f"cost     {m['team_cost']:7.1f}",
    ]
    panel.text(0.02, 0.98, "\n".join(text), va="top", ha="left", family="monospace", fontsize=8)
    handles = [
        Line2D([], [], marker="*", ls="", c="#3182bd", label="robot"),
        Patch(color="#9ecae1", label="finalised"),
        Line2D([], [], marker="x", ls="", c="#e6550d", label="declared present"),
        Line2D([], [], marker="o", ls="", mfc="none", c="#31a354", label="true object"),
        Patch(color="#3b0f70", label="exp. cost (dark = high)"),
    ]
    panel.legend(handles=handles, loc="lower left", fontsize=7, frameon=False)
    fig.tight_layout()
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    frame = np.asarray(canvas.buffer_rgba())[..., :3].copy()
    return frame


class HumanWindow:
    """A pygame window that shows rgb frames (``render_mode="human"``)."""

    def __init__(self, shape: tuple[int, ...], fps: int) -> None:
        """Open a window of the frame's size."""
        os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
        try:
            import pygame
        except ImportError as exc:  # pragma: no cover - depends on the extra
            raise ImportError(
                "render_mode='human' needs pygame: pip install 'regret-search-env[render]'"
            ) from exc
        self._pg: Any = pygame
        pygame.init()
        self._screen = pygame.display.set_mode((shape[1], shape[0]))
        pygame.display.set_caption("regret_search_v0")
        self._clock = pygame.time.Clock()
        self._fps = fps

    def show(self, frame: NDArray[np.uint8]) -> None:
        """Draw one frame and keep the window responsive."""
        pg = self._pg
        surface = pg.surfarray.make_surface(np.transpose(frame, (1, 0, 2)))
        self._screen.blit(surface, (0, 0))
        pg.event.pump()
        pg.display.flip()
        self._clock.tick(self._fps)

    def close(self) -> None:
        """Close the window."""
        self._pg.display.quit()
