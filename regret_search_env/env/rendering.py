"""Rendering of :class:`~regret_search_env.env.regret_search.RegretSearchEnv`.

* ``"ansi"``: a compact text view: the metrics, what the station did this step (who asked,
  the line as it was ordered with each robot's ``p_r``, who was served or turned away),
  the line left waiting, one line per robot; the legend on the first frame only;
* ``"rgb_array"``: a matplotlib frame showing every region (the robot's belief as shading,
  finalised cells, declared objects, true objects, each robot with its id and status) and a
  panel with the station's ordered line (each waiting robot's position and ``p_r``), the
  step counter, the running metrics and a legend;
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
#: The ANSI view's legend (shown on an episode's first frame, or with ``legend=True``).
ANSI_LEGEND = (
    "legend: r<i>[s] robot i with status s: ? deciding (it observed its cell), W waiting in "
    "the line, X served or turned away (it moves this step), . finished; p = its detection's "
    "probability of being right; 1:r3(p=0.88) = position 1 of the line, robot 3; avg line = "
    "mean length of the line as ordered, before the human serves"
)
#: The veil over a finalised cell in the rgb frame (light grey, mostly opaque).
_FINALISED_RGBA = (0.82, 0.82, 0.82, 0.78)


def _fatigue_line(env: RegretSearchEnv) -> str:
    """The human's fatigue and the slope of ``c_H`` it sets (with a fatigue model)."""
    return f"human fatigue {env.fatigue:.2f}  c_H(n) = {env.human_costs[0]:.2f} n"


def _robots(robots: list[int]) -> str:
    return " ".join(f"r{r}" for r in robots) or "none"


def _station_line(env: RegretSearchEnv) -> str:
    """What the station did in the last step: asked, the line as ordered, served, rejected."""
    if not env.history:
        return "this step: (no step yet)"
    ev = env.history[-1]
    ordered = " ".join(
        f"{i + 1}:r{r}(p={p:.2f})" for i, (r, p) in enumerate(zip(ev.line, ev.line_p, strict=True))
    )
    text = (
        f"this step: asked {_robots(ev.requests)}; line as ordered {ordered or '(empty)'}; "
        f"served {_robots(ev.services)}"
    )
    if ev.rejections:
        text += f"; turned away {_robots(ev.rejections)}"
    return text


def render_ansi(env: RegretSearchEnv, *, legend: bool | None = None) -> str:
    """Text view: the metrics; the station's step; the waiting line; each robot.

    Args:
        env: The environment (after ``reset``).
        legend: Whether to end with :data:`ANSI_LEGEND`; ``None`` (what ``env.render()``
            uses): on an episode's first frame only (step 0 or 1), not on every step.
    """
    m = env.metrics()
    cfg = env.config
    waiting = " ".join(f"{i + 1}:r{r}(p={env.pending_p(r):.2f})" for i, r in enumerate(env.line))
    lines = [
        f"step {env.step_count}/{cfg.max_steps}  found {m['objects_found_pct']:.0f}%  "
        f"false alarms {m['false_alarms']:.0f}  services {m['human_services']:.0f}  "
        f"avg line {m['avg_queue_length']:.2f}  mission cost {m['mission_cost']:.1f}",
        _station_line(env),
        "line: " + (waiting or "(nobody waiting after service)"),
    ]
    if env.fatigue is not None:
        lines.insert(1, _fatigue_line(env))
    for r in range(cfg.n_robots):
        row, col = env.robot_cell(r)
        status = _STATUS_CHAR[int(env.robot_status(r))]
        done = env.finalised_map(r).mean()
        lines.append(
            f"r{r:<3d}[{status}] at ({row:2d},{col:2d}) p={env.pending_p(r):.2f} "
            f"done {done:4.0%} declared {int(env.declared_map(r).sum())}"
        )
    if legend or (legend is None and env.step_count <= 1):
        lines.append(ANSI_LEGEND)
    return "\n".join(lines)


def render_rgb(env: RegretSearchEnv, dpi: int = 90) -> NDArray[np.uint8]:
    """An ``(H, W, 3)`` ``uint8`` frame of the whole team and the station's line.

    Each region shows the robot's belief that a cell holds an object (prior for unvisited
    cells, posterior for cells it finalised, 0 or 1 for cells the human checked) as
    shading, finalised cells greyed, cells declared "present", the true objects, the path
    and the robot with its id; the side panel lists the station's ordered line (position,
    robot, ``p_r``), the step counter and the running metrics, above a legend.
    """
    # Drawn on a Figure with an Agg canvas directly: no pyplot, no global backend switch
    # (which would break Jupyter's inline backend).
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.colors import PowerNorm
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    cfg = env.config
    world = env.world
    assert world is not None
    rows, cols = cfg.layout
    height, width = cfg.region_shape
    size = 2.3 if rows * cols > 1 else 4.3  # one region: draw it larger
    fig = Figure(figsize=(size * cols + 3.0, max((size + 0.05) * rows + 0.6, 5.0)), dpi=dpi)
    grid = fig.add_gridspec(rows, cols + 1, width_ratios=[1.0] * cols + [1.25])
    norm = PowerNorm(0.5, vmin=0.0, vmax=1.0)
    line = env.line
    image = None
    for r in range(cfg.n_robots):
        ax = fig.add_subplot(grid[r // cols, r % cols])
        image = ax.imshow(env.belief_map(r), cmap="viridis", norm=norm, interpolation="nearest")
        final = env.finalised_map(r).astype(float)
        # Finalised cells: a light grey veil, opaque enough to tell them from any belief.
        veil = np.zeros((*final.shape, 4))
        veil[final > 0] = _FINALISED_RGBA
        ax.imshow(veil, interpolation="nearest")
        oy, ox = np.nonzero(world.objects[r])
        ax.scatter(
            ox, oy, marker="o", s=30, facecolors="none", edgecolors="#00e5ff", linewidths=1.2
        )
        dy, dx = np.nonzero(env.declared_map(r))
        ax.scatter(
            dx, dy, marker="X", s=70, c="#d62728", edgecolors="white", linewidths=0.7, zorder=3
        )
        path = np.asarray(env.robot_path(r))
        ax.plot(path[:, 1], path[:, 0], c="white", lw=0.7, alpha=0.8)
        cy, cx = env.robot_cell(r)
        ax.scatter([cx], [cy], marker="*", s=140, c="#d62728", edgecolors="white", linewidths=0.8)
        ax.annotate(
            str(r),
            (cx, cy),
            xytext=(4, 4),
            textcoords="offset points",
            color="white",
            fontsize=8,
            fontweight="bold",
        )
        status = int(env.robot_status(r))
        label = {
            0: "deciding",
            1: f"in line at {line.index(r) + 1}" if r in line else "waiting",
            2: "leaving line",
            3: "finished",
        }[status]
        done = int(final.sum())
        ax.set_title(f"robot {r}: {label}\n{done}/{height * width} cells done", fontsize=8)
        ax.set_xticks([])
        ax.set_yticks([])
    panel = fig.add_subplot(grid[:, cols])
    panel.set_axis_off()
    text = [f"step {env.step_count} / {cfg.max_steps}", "", "station line (after service):"]
    if line:
        text.append("  pos  robot   p_r")
        text += [f"  {i + 1:>3}  {r:>5}  {env.pending_p(r):.2f}" for i, r in enumerate(line)]
    else:
        text.append("  (empty)")
    m = env.metrics()
    text += [
        "",
        f"objects found {m['objects_found_pct']:5.1f} %",
        f"false alarms  {m['false_alarms']:5.0f}",
        f"human services{m['human_services']:6.0f}",
        f"avg line      {m['avg_queue_length']:5.2f}",
        f"mission cost{m['mission_cost']:8.1f}",
    ]
    if env.fatigue is not None:
        text += ["", _fatigue_line(env)]
    panel.text(0.0, 1.0, "\n".join(text), va="top", ha="left", family="monospace", fontsize=8)
    handles = [
        Line2D([], [], marker="*", ls="", c="#d62728", ms=10, label="robot (id)"),
        Line2D([], [], c="white", marker="", lw=1.5, label="path so far"),
        Patch(color=_FINALISED_RGBA[:3], label="finalised cell"),
        Line2D(
            [], [], marker="X", ls="", c="#d62728", mec="white", ms=9, label='declared "present"'
        ),
        Line2D([], [], marker="o", ls="", mfc="none", mew=1.2, c="#00e5ff", label="true object"),
    ]
    legend = panel.legend(handles=handles, loc="lower left", fontsize=7, frameon=True)
    legend.get_frame().set_facecolor("#444444")
    for t in legend.get_texts():
        t.set_color("white")
    if image is not None:
        cax = panel.inset_axes([0.05, 0.36, 0.85, 0.03])
        bar = fig.colorbar(image, cax=cax, orientation="horizontal")
        bar.set_label("belief: object present", fontsize=7)
        bar.ax.tick_params(labelsize=6)
    fig.subplots_adjust(left=0.01, right=0.99, top=0.9, bottom=0.02, wspace=0.08, hspace=0.35)
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    return np.asarray(canvas.buffer_rgba())[..., :3].copy()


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
