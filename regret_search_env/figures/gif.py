"""An animated GIF of a whole episode (``render_mode="rgb_array"``), one palette for all frames."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from regret_search_env._validation import check_int, fail
from regret_search_env.agents.teams import make_team
from regret_search_env.figures.common import PathLike, check_writable_file


def _frame_steps(n_steps: int, max_frames: int) -> set[int]:
    """Steps (0 = after reset) to render: all, or ``max_frames`` spread evenly, ends kept."""
    if max_frames < 2:
        raise fail("max_frames", max_frames, "an integer >= 2 (the first and the last frame)")
    if n_steps + 1 <= max_frames:
        return set(range(n_steps + 1))
    picks = np.round(np.linspace(0, n_steps, max_frames)).astype(int)
    return {int(v) for v in picks} | {0, n_steps}


def _shared_palette(frames: Sequence[np.ndarray], exact: int = 64) -> Any:
    """One ``P``-mode palette image for all ``frames``, so every frame uses the same colours.

    Quantising each frame on its own (Pillow's default when saving a GIF) picks a palette
    per frame, and a colour shown in every frame (the colour bar, a region's shading) then
    changes from frame to frame. The shared palette keeps the ``exact`` colours that cover
    the most pixels over all frames as they are (the background, flat cells, the markers'
    fill) and fits the other entries (Pillow's octree) to the remaining distinct colours,
    each weighted by the square root of its pixel count, so that small areas (the colour
    bar's ends, anti-aliased edges) keep a near colour instead of yielding to large ones.
    On an episode's frames this is about 1.5 of 765 off per pixel on average (sum over
    R, G, B), under 25 on the colour bar.
    """
    from PIL import Image

    packed, counts = np.unique(
        np.concatenate(
            [
                (
                    f[..., 0].astype(np.uint32) << 16 | f[..., 1].astype(np.uint32) << 8 | f[..., 2]
                ).ravel()
                for f in (np.asarray(f) for f in frames)
            ]
        ),
        return_counts=True,
    )

    def rgb(values: np.ndarray) -> np.ndarray:
        return np.stack([values >> 16, (values >> 8) & 255, values & 255], axis=1).astype(np.uint8)

    if packed.size <= 256:
        chosen = rgb(packed)
    else:
        by_count = np.argsort(-counts, kind="stable")
        keep, rest = by_count[:exact], by_count[exact:]
        weighted = np.repeat(rgb(packed[rest]), np.ceil(np.sqrt(counts[rest])).astype(int), axis=0)
        fitted = Image.fromarray(weighted.reshape(1, -1, 3)).quantize(
            256 - exact, method=Image.Quantize.FASTOCTREE, dither=Image.Dither.NONE
        )
        fitted_rgb = np.asarray(fitted.getpalette()[: 3 * (256 - exact)], np.uint8)
        chosen = np.concatenate([rgb(packed[keep]), fitted_rgb.reshape(-1, 3)])
    flat = np.empty((256, 3), np.uint8)
    flat[: len(chosen)] = chosen
    flat[len(chosen) :] = chosen[0]  # unused entries repeat a used colour
    palette = Image.new("P", (1, 1))
    palette.putpalette(flat.ravel().tolist())
    return palette


def record_gif(
    scenario: str,
    team: str,
    seed: int,
    path: PathLike,
    max_frames: int = 80,
    fps: int = 4,
    console: Any | None = None,
    **kw: Any,
) -> Path:
    """Render one episode (``render_mode="rgb_array"``) to an animated GIF.

    The episode is played twice on the same seed: once without rendering, to learn its
    length, then again rendering only the frames kept (rendering is the expensive part,
    about half a second a frame). Teams and worlds are deterministic given the seed, so
    both plays are the same episode. Episodes longer than ``max_frames`` frames are
    subsampled evenly; the first frame (after reset) and the last one (the final state)
    are always kept. All frames share one palette (:func:`_shared_palette`), so a colour
    means the same in every frame.

    Args:
        scenario: A scenario name.
        team: A team name of :func:`~regret_search_env.agents.teams.make_team`.
        seed: The world's seed.
        path: Where to write the GIF.
        max_frames: Most frames in the GIF (at least 2).
        fps: Frames per second of the animation (at least 1).
        console: A :class:`rich.console.Console` to show a progress bar on while the
            frames are rendered (``None``: no output).
        **kw: Forwarded to ``make_team`` (e.g. ``max_steps=6`` for a short episode).

    Returns:
        ``path`` as a :class:`~pathlib.Path`.
    """
    from contextlib import nullcontext

    from PIL import Image
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeElapsedColumn

    max_frames = check_int("max_frames", max_frames, low=2)
    fps = check_int("fps", fps, low=1)
    out = check_writable_file(path)  # before the rendering, not after it
    env, agent = make_team(team, scenario, seed=seed, **kw)
    observations, _ = env.reset(seed=seed)
    agent.reset(seed)
    while env.agents:
        observations, *_ = env.step(agent.act(observations))
    keep = _frame_steps(env.step_count, max_frames)

    bar = (
        Progress(
            "[progress.description]{task.description}",
            BarColumn(),
            MofNCompleteColumn(),
            TimeElapsedColumn(),
            console=console,
            transient=False,
        )
        if console is not None
        else None
    )
    with bar if bar is not None else nullcontext():
        task = bar.add_task(f"recording {Path(path).name}", total=len(keep)) if bar else None

        def grab() -> np.ndarray:
            frame = np.asarray(env.render())
            if bar is not None and task is not None:
                bar.advance(task)
            return frame

        env, agent = make_team(team, scenario, seed=seed, render_mode="rgb_array", **kw)
        observations, _ = env.reset(seed=seed)
        agent.reset(seed)
        frames = [grab()]
        while env.agents:
            observations, *_ = env.step(agent.act(observations))
            if env.step_count in keep or not env.agents:
                frames.append(grab())
        env.close()
    palette = _shared_palette(frames)
    images = [
        Image.fromarray(f).quantize(palette=palette, dither=Image.Dither.NONE) for f in frames
    ]
    try:
        images[0].save(
            out,
            format="GIF",
            save_all=True,
            append_images=images[1:],
            duration=round(1000 / fps),
            loop=0,
            optimize=False,
        )
    except OSError as err:
        raise fail("path", str(path), f"a writable file ({err.strerror or err})") from err
    return out
