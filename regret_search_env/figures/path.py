"""The path figure: expected local cost, visited cells, the path so far and the plan."""

from __future__ import annotations

import itertools
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch, Rectangle

from regret_search_env.figures.common import PathLike, save_figure


def plot_path(snapshot: dict[str, Any], path: PathLike) -> Path:
    """One robot's planning problem: cost shading, visited area, the path and the plan.

    Like the paper's path-planning figure (docs/model.md section 7): the expected local cost
    ``(1 - pbar) c_w`` of each cell is the shading (dark = costly, colour bar over the
    region's own range, so small differences show); cells already visited are greyed and
    hatched; the visited path is a white line from the start cell (white dot) to the
    current position (a star); the receding-horizon DP's plan from there to the horizon's
    end is a cyan line with arrows, its cells outlined in cyan; green rings are the true
    objects. A good plan stays in the robot's vicinity and favours light cells. The model's
    programme does not remember cells within its look-ahead, so a plan may go back and
    forth between cheap neighbours; the title gives its moves and distinct cells.

    Args:
        snapshot: A :func:`.record_path` dict.
        path: Where to write the PNG.

    Returns:
        ``path`` as a :class:`~pathlib.Path`.
    """
    h, w = (int(v) for v in snapshot["region_shape"])
    cost = np.asarray(snapshot["expected_cost"], dtype=float).reshape(h, w)
    visited = np.asarray(snapshot["visited_path"], dtype=float).reshape(-1, 2)
    planned = np.asarray(snapshot["planned_path"], dtype=float).reshape(-1, 2)
    cur = (float(snapshot["current"][0]), float(snapshot["current"][1]))
    objects = np.asarray(snapshot["objects"], dtype=bool).reshape(h, w)
    side = float(np.clip(0.4 * max(h, w), 4.5, 9.0))
    fig = Figure(figsize=(side * w / max(h, w) + 2.2, side * h / max(h, w) + 2.3))
    fig.set_layout_engine("constrained")
    ax = fig.add_subplot()
    lo, hi = float(cost.min()), float(cost.max())
    if hi - lo < 1e-9:
        lo, hi = lo - 0.5, hi + 0.5
    image = ax.imshow(cost, cmap="magma", vmin=lo, vmax=hi, interpolation="nearest", origin="upper")
    bar = fig.colorbar(image, ax=ax, shrink=0.9, pad=0.02)
    bar.set_label("expected local cost  l_j = (1 - pbar_j) c_w   (dark = costly)")
    # Visited area: every cell the robot has stood on, greyed and hatched.
    for r, c in sorted({(int(r), int(c)) for r, c in visited}):
        ax.add_patch(
            Rectangle(
                (c - 0.5, r - 0.5),
                1,
                1,
                facecolor=(0.8, 0.8, 0.8, 0.85),
                edgecolor=(0.3, 0.3, 0.3, 0.9),
                hatch="////",
                lw=0.0,
                zorder=2,
            )
        )
    oy, ox = np.nonzero(objects)
    ax.scatter(ox, oy, s=60, facecolors="none", edgecolors="#39e75f", linewidths=1.6, zorder=3)
    if len(visited):
        ax.plot(visited[:, 1], visited[:, 0], color="white", lw=1.8, zorder=4)
        ax.scatter(
            visited[:1, 1],
            visited[:1, 0],
            marker="o",
            s=60,
            c="white",
            edgecolors="black",
            zorder=5,
        )
    distinct = sorted({(int(r), int(c)) for r, c in planned})
    for r, c in distinct:
        ax.add_patch(
            Rectangle(
                (c - 0.5, r - 0.5),
                1,
                1,
                facecolor="none",
                edgecolor="#00e5ff",
                lw=1.8,
                zorder=5,
            )
        )
    if len(planned):
        chain = np.vstack([np.asarray([cur]), planned])
        ax.plot(chain[:, 1], chain[:, 0], color="#00e5ff", lw=1.8, zorder=6)
        seen: set[tuple[float, ...]] = set()
        for a, b in itertools.pairwise(chain):
            key = (*a, *b)
            if key in seen:  # a plan that bounces repeats its moves: one arrow each
                continue
            seen.add(key)
            ax.annotate(
                "",
                xy=(b[1], b[0]),
                xytext=(a[1], a[0]),
                arrowprops={
                    "arrowstyle": "-|>",
                    "color": "#00e5ff",
                    "lw": 1.5,
                    "shrinkA": 0,
                    "shrinkB": 4,
                    "mutation_scale": 12,
                },
                zorder=6,
            )
    ax.scatter(
        [cur[1]],
        [cur[0]],
        marker="*",
        s=340,
        c="#ffd400",
        edgecolors="black",
        linewidths=1.0,
        zorder=8,
    )
    ax.set_xlim(-0.5, w - 0.5)
    ax.set_ylim(h - 0.5, -0.5)
    step_x = max(1, w // 10)
    step_y = max(1, h // 10)
    ax.set_xticks(range(0, w, step_x))
    ax.set_yticks(range(0, h, step_y))
    ax.set_xlabel("column")
    ax.set_ylabel("row")
    ax.set_title(
        f"{snapshot['scenario']}: {snapshot['team']} team, seed {snapshot['seed']}, "
        f"robot {snapshot['robot']} at step {snapshot['step']}\n"
        f"{len(visited)} cells visited; plan to the horizon's end (h = "
        f"{snapshot.get('horizon', '?')}, kappa = {snapshot.get('kappa', '?')}): "
        f"{len(planned)} moves over {len(distinct)} distinct cells",
        fontsize=10,
    )
    handles = [
        Patch(facecolor=(0.8, 0.8, 0.8), edgecolor="#444444", hatch="////", label="visited"),
        Line2D([], [], color="white", lw=1.8, marker="o", mec="black", label="path so far"),
        Line2D([], [], marker="*", ls="", ms=14, mfc="#ffd400", mec="black", label="robot now"),
        Line2D(
            [],
            [],
            color="#00e5ff",
            lw=1.8,
            marker="s",
            mfc="none",
            ms=8,
            label="plan to horizon end",
        ),
        Line2D(
            [],
            [],
            marker="o",
            ls="",
            ms=8,
            mfc="none",
            mec="#39e75f",
            mew=1.6,
            label="true object",
        ),
    ]
    fig.legend(
        handles=handles,
        loc="outside lower center",
        ncols=5,
        fontsize=8,
        facecolor="#555555",
        labelcolor="white",
        framealpha=1.0,
    )
    return save_figure(fig, path)
