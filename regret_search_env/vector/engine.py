"""``B`` independent episodes stepped together: :class:`VectorSearch`.

The batch holds one :class:`~regret_search_env.vector.state.BatchState` and advances every
active episode with one call of the compiled step (:mod:`regret_search_env.vector.kernels`),
so a step of 1,024 episodes costs three compiled calls instead of 1,024 Python steps. Each
episode is bit-identical to :class:`~regret_search_env.env.regret_search.RegretSearchEnv`
on the same seed and configuration: same worlds (drawn by the same generator calls), same
trajectories, rewards, observations and metrics (``tests/test_vector.py``).

The compiled step covers the configurations whose pieces are compiled in the environment
too: a station model with a separable form (regret, expected value and their variants), the
``"paper"`` and ``"fifo"`` orderings and the DP planner with revisits (``"dp"``,
``"greedy"``), with every accounting, stop rule, exchange, decision probability and fatigue
model. Any other configuration runs on the ``"reference"`` engine: the same interface over
one environment per episode (the environment's own step), identical results at the
environment's speed. :func:`compiled_support` says which applies and why.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from regret_search_env._validation import check_choice, check_int, fail
from regret_search_env.core.mechanics import line_terms
from regret_search_env.core.metrics import episode_metrics
from regret_search_env.core.state import RobotStatus, start_tables
from regret_search_env.decision.models import SeparableModel
from regret_search_env.env.observation import line_positions
from regret_search_env.env.regret_search import MAX_SEED, RegretSearchEnv
from regret_search_env.planning import HAVE_KERNEL, DPPlanner
from regret_search_env.vector.kernels import HAVE_BATCH_KERNEL, move_phase, observe, station_phase
from regret_search_env.vector.state import BatchState, EpisodeView, check_batch_memory
from regret_search_env.world import World

__all__ = ["ENGINES", "MAX_ROBOTS", "VectorSearch", "compiled_support"]

#: The engines of :class:`VectorSearch`: ``"auto"`` (compiled where supported), ``"compiled"``
#: (refuse a configuration it does not cover) and ``"reference"`` (one environment per episode).
ENGINES = ("auto", "compiled", "reference")
#: The most robots the compiled step sums in numpy's order (one block of numpy's pairwise sum).
MAX_ROBOTS = 128
#: The action mask by status (as the environment's infos give it).
_MASKS = np.array([[1, int(s == RobotStatus.PENDING)] for s in sorted(RobotStatus)], dtype=np.int8)


def compiled_support(env: RegretSearchEnv) -> list[str]:
    """Why the compiled step cannot run ``env``'s configuration (empty: it can).

    Args:
        env: An environment of the configuration (its station model, ordering, planner).
    """
    reasons = []
    if not (HAVE_BATCH_KERNEL and HAVE_KERNEL):
        reasons.append("numba is not installed")
    if env.station_model.separable_rule() is None:
        reasons.append(
            f"the station model {type(env.station_model).__name__} has no separable form"
        )
    if env.ordering not in ("paper", "fifo"):
        reasons.append(f"ordering {env.ordering!r} is not compiled (paper and fifo are)")
    planner = env.planner
    if not (isinstance(planner, DPPlanner) and planner.revisits):
        reasons.append(
            f"planner {env.config.planner!r} (revisits={env.config.revisits}) is not compiled"
        )
    elif not planner.kernel_applies(np.array([float(env.config.c_wrong)])):
        reasons.append("the costs are too large for the compiled DP kernel")
    if env.config.n_robots > MAX_ROBOTS:
        reasons.append(f"n_robots = {env.config.n_robots} > {MAX_ROBOTS}")
    if env.fixed_world is not None:
        reasons.append("an explicit world (the batch draws a world per episode)")
    if env.plan_hook is not None:
        reasons.append("a plan_hook is set")
    return reasons


class VectorSearch:
    """``B`` episodes of one configuration in one state, stepped by one compiled call.

    Build it from an environment of the configuration (its station, ordering and planner
    are used; the environment itself is not stepped by the compiled engine)::

        env = regret_search_v0.parallel_env("high_accuracy_low_cost")
        batch = VectorSearch(env, n_envs=1024)
        obs, infos = batch.reset(seed=range(10_000, 11_024))
        obs, rewards, terminated, truncated, infos = batch.step(actions)  # (B, R) int

    Observations are ``(B, R, D)`` float32 (the environment's layout), rewards ``(B, R)``
    float64, ``terminated`` and ``truncated`` ``(B,)`` bool, ``infos["action_mask"]``
    ``(B, R, 2)`` int8. An episode that ends is reset in the same call from its own
    generator (as ``env.reset()`` continues it) when ``autoreset`` is on:
    ``infos["final_observation"]`` then holds the observations it ended with and
    ``infos["final_metrics"]`` maps each such episode to its :meth:`metrics` (and
    ``"final_returns"``, ``"final_counts"`` to its :meth:`returns` and :meth:`counts`). Episodes can
    be reset on their own (:meth:`reset_episodes`, e.g. with the next seed of a list) and
    paused (:meth:`pause`); paused episodes are not stepped and their actions are ignored.

    Args:
        env: An environment of the configuration.
        n_envs: ``B``, the episodes held at once (``>= 1``).
        engine: One of :data:`ENGINES`.
        autoreset: Reset an ended episode in the step that ends it (``False``: pause it).

    Raises:
        ValueError: For a bad argument, or ``engine="compiled"`` on a configuration the
            compiled step does not cover (the message says why).
    """

    def __init__(
        self,
        env: RegretSearchEnv,
        n_envs: int,
        *,
        engine: str = "auto",
        autoreset: bool = True,
    ) -> None:
        """See the class docstring."""
        if not isinstance(env, RegretSearchEnv):
            env = getattr(env, "unwrapped", env)
            if not isinstance(env, RegretSearchEnv):
                raise fail("env", env, "a RegretSearchEnv (regret_search_v0.parallel_env())")
        self.n_envs = check_int("n_envs", n_envs, low=1)
        check_choice("engine", engine, ENGINES)
        check_batch_memory(env.config, self.n_envs)
        reasons = compiled_support(env)
        if engine == "compiled" and reasons:
            raise fail("engine", engine, "'auto' or 'reference' here: " + "; ".join(reasons))
        #: Whether the compiled step runs (else one environment per episode).
        self.compiled = engine != "reference" and not reasons
        #: Why the compiled step does not run (empty when it does, or when not asked for).
        self.unsupported = reasons if engine != "reference" else ["engine='reference' asked for"]
        self.autoreset = bool(autoreset)
        self.env = env
        self.config = cfg = env.config
        self.layout = env.layout
        self.n_robots = cfg.n_robots
        self.n_cells = cfg.cells_per_region
        self._has_fatigue = cfg.fatigue is not None
        self._rngs: list[np.random.Generator | None] = [None] * self.n_envs
        self._started = np.zeros(self.n_envs, dtype=bool)
        #: Seconds of :meth:`step` spent in the compiled ``station`` phase (decide, order,
        #: serve, tire), the ``planner`` (the DP kernel), the ``move`` phase (move, end,
        #: observe), ``reset`` (ended episodes: metrics and new worlds) and in all (``total``).
        self.timings = dict.fromkeys(("station", "planner", "move", "reset", "total"), 0.0)
        self._last_line = np.zeros(self.n_envs, dtype=np.int64)
        self.obs = np.zeros((self.n_envs, self.n_robots, self.layout.size), dtype=np.float32)
        if self.compiled:
            self._build_compiled()
        else:
            self._envs = [_copy_env(env) for _ in range(self.n_envs)]
            self._active = np.zeros(self.n_envs, dtype=bool)

    # -- construction --------------------------------------------------------------------------
    def _build_compiled(self) -> None:
        env, cfg = self.env, self.config
        n, r, cells = self.n_envs, self.n_robots, self.n_cells
        self.state = BatchState.empty(n, r, cells)
        model = env.station_model
        assert isinstance(model, SeparableModel)
        self._model = model
        planner = env.planner
        assert isinstance(planner, DPPlanner)
        self._scan = planner.scan_tables()
        self._dp = planner.batch_kernel()
        self.memo = planner.memo(n * r)
        costs = (
            cfg.schedule.values(r)
            if cfg.fatigue is None
            else cfg.fatigue.costs(cfg.fatigue.start(), r)
        )
        self._start_costs = np.asarray(costs, dtype=np.float64)
        x, y, finite, monotone = line_terms(model, self._start_costs, cfg.c_wrong, cfg.cost_range)
        if not finite:
            raise fail(
                "station", type(model).__name__, "a model with finite terms on this schedule"
            )
        self._start_terms = (x, y, bool(monotone))
        self._rule = int(model.separable_rule())  # type: ignore[arg-type]
        self._method = {"paper": 0, "fifo": 1}[env.ordering]
        self._travel = env.mechanics.travel_costs
        self._template = _template(env)
        self._line_pos = line_positions(r)
        # Work space of the step.
        self._cand = np.zeros(r, dtype=np.int64)
        self._order = np.zeros(r, dtype=np.int64)
        self._is_request = np.zeros(r, dtype=np.bool_)
        self._mover_flat = np.zeros(n * r, dtype=np.int64)
        self._mover_cell = np.zeros(n * r, dtype=np.int64)
        self._next = np.zeros(n * r, dtype=np.int64)
        self._actions = np.zeros((n, r), dtype=np.int64)

    # -- episodes ------------------------------------------------------------------------------
    def reset(
        self, seed: int | Sequence[int | None] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[NDArray[np.float32], dict[str, Any]]:
        """Start every episode: from ``seed[b]`` (a sequence of ``B`` seeds, or ``None``).

        An integer ``s`` seeds episode ``b`` with ``s + b``; ``None`` continues each
        episode's generator (a fresh one the first time), as ``env.reset()`` does.

        Returns:
            The ``(B, R, D)`` observations and ``{"action_mask": (B, R, 2)}``.
        """
        if options is not None and not isinstance(options, dict):
            raise fail("options", options, "None or a dict")
        if seed is None or (isinstance(seed, (int, np.integer)) and not isinstance(seed, bool)):
            seeds: list[int | None] = (
                [None] * self.n_envs
                if seed is None
                else [int(seed) + b for b in range(self.n_envs)]
            )
        else:
            seeds = list(seed)
            if len(seeds) != self.n_envs:
                raise fail("seed", f"{len(seeds)} seeds", f"{self.n_envs} seeds (one per episode)")
        self.reset_episodes(range(self.n_envs), seeds)
        return self.obs.copy(), {"action_mask": self.action_masks()}

    def reset_episodes(self, episodes: Sequence[int], seeds: Sequence[int | None]) -> None:
        """Start episodes ``episodes`` anew from ``seeds`` (``None``: continue their generator).

        The episodes become active; their observations are in ``obs``.
        """
        episodes = [check_int("episode", b, low=0, high=self.n_envs - 1) for b in episodes]
        if len(seeds) != len(episodes):
            raise fail("seeds", f"{len(seeds)} seeds", f"one per episode ({len(episodes)})")
        if len(set(episodes)) != len(episodes):
            twice = next(b for b in episodes if episodes.count(b) > 1)
            raise fail("episodes", f"episode {twice} twice", "distinct episode indices")
        for s in seeds:
            if s is not None:
                check_int("seed", s, low=0, high=MAX_SEED)
        if not episodes:
            return
        if not self.compiled:
            for b, s in zip(episodes, seeds, strict=True):
                obs, _ = self._envs[b].reset(seed=None if s is None else int(s))
                self.obs[b] = np.stack(list(obs.values()))
                self._active[b] = True
            self._started[episodes] = True
            return
        for b, s in zip(episodes, seeds, strict=True):
            if s is not None or self._rngs[b] is None:
                self._rngs[b] = np.random.default_rng(None if s is None else int(s))
        idx = np.array(episodes, dtype=np.int64)
        self._start_episodes(idx, [self._draw_world(b) for b in episodes])
        self._started[idx] = True
        st = self.state
        observe(
            idx, self.obs, self._template, st.p_correct, st.observed, st.priors, st.cell,
            st.status, st.line, st.line_len, self._line_pos, st.final_count,
            float(self.n_cells), st.human_costs, self.layout.c_scale, st.n_declared,
            st.k_target, st.t, self.config.max_steps, st.fatigue,
        )  # fmt: skip

    def _draw_world(self, b: int) -> World:
        rng = self._rngs[b]
        assert rng is not None
        return self.config.draw_world(rng)

    def _start_episodes(self, idx: NDArray[np.int64], worlds: list[World]) -> None:
        """Fill slots ``idx`` with the starts of episodes on ``worlds`` (SearchState.start).

        The episodes' tables are computed stacked, in one call per table: every entry is
        elementwise, so each episode gets the floats it gets alone.
        """
        cfg, st, r, cells = self.config, self.state, self.n_robots, self.n_cells
        k = len(worlds)
        priors = np.stack([w.priors for w in worlds]).reshape(k, r, cells)
        observed = np.stack([w.observations for w in worlds]).reshape(k, r, cells)
        p_correct, local_cost = start_tables(
            priors, observed, cfg.sensors, cfg.c_wrong, cfg.decision_p
        )
        w = np.broadcast_to(self._model.weight_unchecked(p_correct), p_correct.shape)
        if not np.isfinite(w).all():
            raise fail(
                "station",
                type(self._model).__name__,
                "a model with finite weights w(p) (or engine='reference')",
            )
        st.priors[idx] = priors
        st.p_correct[idx] = p_correct
        st.local_cost[idx] = local_cost
        st.weights[idx] = w
        st.observed[idx] = observed
        st.human[idx] = np.stack([w.human_observations for w in worlds]).reshape(k, r, cells)
        st.objects[idx] = np.stack([w.objects for w in worlds]).reshape(k, r, cells)
        start = cfg.start_index
        st.visited[idx] = False
        st.visited[idx, :, start] = True
        st.final[idx] = False
        st.declared[idx] = False
        st.cell[idx] = start
        st.status[idx] = int(RobotStatus.PENDING)
        for name in ("final_count", "admitted_cost", "returns", "rewards", "end_charges", "moving",
                     "found", "served"):  # fmt: skip
            getattr(st, name)[idx] = 0
        st.line_len[idx] = 0
        st.human_costs[idx] = self._start_costs
        st.line_x[idx], st.line_y[idx] = self._start_terms[0], self._start_terms[1]
        st.monotone[idx] = self._start_terms[2]
        st.k_target[idx] = cfg.n_objects
        st.fatigue[idx] = cfg.fatigue.start() if cfg.fatigue is not None else -1.0
        for name in ("fatigue_sum", "t", "n_final", "n_declared", "services", "requests",
                     "rejections", "queue_sum", "overtakes", "team_cost", "cost_wrong",
                     "cost_human", "cost_travel", "cost_missed"):  # fmt: skip
            getattr(st, name)[idx] = 0
        st.terminated[idx] = False
        st.truncated[idx] = False
        st.path[idx, :, 0] = start
        st.path_len[idx] = 1
        st.active[idx] = True
        self.memo.valid[(idx[:, None] * r + np.arange(r)).ravel()] = False  # rows b * R + robot

    def pause(self, episodes: Sequence[int]) -> None:
        """Stop stepping ``episodes`` until they are reset (their actions are then ignored)."""
        active = self.state.active if self.compiled else self._active
        for b in episodes:
            active[check_int("episode", b, low=0, high=self.n_envs - 1)] = False

    @property
    def active(self) -> NDArray[np.bool_]:
        """``(B,)`` which episodes a step advances (a copy)."""
        return (self.state.active if self.compiled else self._active).copy()

    # -- the step ------------------------------------------------------------------------------
    def step(
        self, actions: NDArray[np.integer]
    ) -> tuple[
        NDArray[np.float32],
        NDArray[np.float64],
        NDArray[np.bool_],
        NDArray[np.bool_],
        dict[str, Any],
    ]:
        """Advance every active episode by one step under ``actions`` (``(B, R)``, 0 or 1).

        Returns:
            ``(obs, rewards, terminated, truncated, infos)``; see the class docstring.
            Entries of paused episodes are zero (rewards) and False (ends).

        Raises:
            ValueError: If ``actions`` is not ``(B, R)`` of 0s and 1s (the message says so).
            gymnasium.error.ResetNeeded: Before :meth:`reset`.
        """
        if not self._started.any():
            import gymnasium

            raise gymnasium.error.ResetNeeded("call reset() before step()")
        start = time.perf_counter()
        acts = self._check_actions(actions)
        if self.compiled:
            rewards, terminated, truncated = self._step_compiled(acts)
        else:
            rewards, terminated, truncated = self._step_reference(acts)
        done = np.flatnonzero(terminated | truncated)
        infos: dict[str, Any] = {}
        if done.size:
            t0 = time.perf_counter()
            infos["final_observation"] = self.obs.copy()
            infos["final_metrics"] = {int(b): self.metrics(int(b)) for b in done}
            infos["final_returns"] = {int(b): self.returns(int(b)) for b in done}
            found, served = self.counts()
            infos["final_counts"] = {int(b): (found[b], served[b]) for b in done}
            if self.autoreset:
                self.reset_episodes(done.tolist(), [None] * done.size)
            else:
                self.pause(done.tolist())
            self.timings["reset"] += time.perf_counter() - t0
        infos["action_mask"] = self.action_masks()
        self.timings["total"] += time.perf_counter() - start
        return self.obs.copy(), rewards, terminated, truncated, infos

    def _check_actions(self, actions: Any) -> NDArray[np.int64]:
        acts = np.asarray(actions)
        shape = (self.n_envs, self.n_robots)
        if acts.shape != shape:
            raise fail("actions", f"shape {acts.shape}", f"shape {shape} (episodes x robots)")
        if acts.dtype.kind not in "biu" or (acts.size and (acts.min() < 0 or acts.max() > 1)):
            raise fail("actions", "values", "0 (accept own detection) or 1 (ask the human)")
        out = self._actions if self.compiled else np.zeros(shape, dtype=np.int64)
        out[:] = acts
        return out

    def _step_compiled(
        self, acts: NDArray[np.int64]
    ) -> tuple[NDArray[np.float64], NDArray[np.bool_], NDArray[np.bool_]]:
        st, cfg = self.state, self.config
        fatigue = cfg.fatigue
        before = st.fatigue.copy() if fatigue is not None else None
        queued = st.queue_sum.copy()
        t0 = time.perf_counter()
        n_movers = station_phase(
            st.active, acts, st.status, st.cell, st.p_correct, st.weights, st.observed,
            st.human, st.objects, st.final, st.declared, st.final_count, st.n_final,
            st.n_declared, st.line, st.line_len, st.admitted_cost, st.human_costs, st.line_x,
            st.line_y, st.monotone, st.fatigue, st.fatigue_sum, st.t, st.requests,
            st.rejections, st.services, st.queue_sum, st.overtakes, st.cost_wrong,
            st.cost_human, st.rewards, st.moving, self._rule, self._method, cfg.service_rate,
            float(cfg.c_wrong), cfg.human_cost_at == "service", cfg.exchange == "same_step",
            fatigue is not None, 0.0 if fatigue is None else float(fatigue.rate),
            0.0 if fatigue is None else float(fatigue.fresh_slope),
            0.0 if fatigue is None else float(fatigue.tired_slope), self._cand, self._order,
            self._is_request, self._mover_flat, self._mover_cell, st.found, st.served,
        )  # fmt: skip
        t1 = time.perf_counter()
        if n_movers:
            b, r, n = self.n_envs, self.n_robots, self.n_cells
            memo = self.memo
            robots = self._mover_flat[:n_movers]
            self._dp(
                *self._scan, st.visited.reshape(b * r, n), st.local_cost.reshape(b * r, n),
                st.cell.reshape(b * r), robots, memo.values, memo.bound, memo.bound_cell,
                memo.links, memo.previous, memo.valid, memo.scale, True, True,
                self._next[:n_movers],
                memo.counters,
            )  # fmt: skip
        t2 = time.perf_counter()
        move_phase(
            st.active, st.status, st.cell, st.visited, st.final, st.objects, st.final_count,
            st.n_final, st.n_declared, st.line, st.line_len, st.human_costs, st.fatigue, st.t,
            st.cost_travel, st.team_cost, st.cost_missed, st.end_charges, st.returns,
            st.rewards, st.terminated, st.truncated, st.path, st.path_len, self._mover_flat,
            self._mover_cell, self._next, n_movers, self._travel, cfg.region_shape[1],
            cfg.stop_rule == "declared", st.k_target, cfg.max_steps, float(cfg.c_wrong),
            cfg.reward == "mission", self.obs, self._template, st.p_correct, st.observed,
            st.priors, self._line_pos, self.layout.c_scale, float(self.n_cells),
        )  # fmt: skip
        timings = self.timings
        timings["station"] += t1 - t0
        timings["planner"] += t2 - t1
        timings["move"] += time.perf_counter() - t2
        if before is not None:
            changed = np.flatnonzero(st.fatigue != before)
            if changed.size:
                x, y, finite, monotone = line_terms(
                    self._model, st.human_costs[changed], cfg.c_wrong, cfg.cost_range
                )
                if not finite.all():
                    raise fail(
                        "station",
                        type(self._model).__name__,
                        "a model with finite terms at every fatigue (or engine='reference')",
                    )
                st.line_x[changed], st.line_y[changed], st.monotone[changed] = x, y, monotone
        self._last_line = st.queue_sum - queued
        rewards = np.where(st.active[:, None], st.rewards, 0.0)
        terminated = st.terminated & st.active
        truncated = st.truncated & st.active
        return rewards, terminated, truncated

    def _step_reference(
        self, acts: NDArray[np.int64]
    ) -> tuple[NDArray[np.float64], NDArray[np.bool_], NDArray[np.bool_]]:
        n = self.n_envs
        rewards = np.zeros((n, self.n_robots))
        terminated = np.zeros(n, dtype=bool)
        truncated = np.zeros(n, dtype=bool)
        agents = self.env.possible_agents
        self._last_line = np.zeros(n, dtype=np.int64)
        for b in np.flatnonzero(self._active).tolist():
            env = self._envs[b]
            action = dict(zip(agents, acts[b].tolist(), strict=True))
            obs, rew, term, trunc, _ = env.step(action)
            self._last_line[b] = len(env.history[-1].line)
            self.obs[b] = np.stack(list(obs.values()))
            rewards[b] = list(rew.values())
            terminated[b] = term[agents[0]]
            truncated[b] = trunc[agents[0]]
        return rewards, terminated, truncated

    # -- inspection ----------------------------------------------------------------------------
    def line_lengths(self) -> NDArray[np.int64]:
        """``(B,)`` each episode's line length after the station's ordering in the last step.

        (0 for episodes that were not stepped.)
        """
        return self._last_line.copy()

    def counts(self) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
        """``(B, R)`` each robot's objects found and services received in its episode so far.

        The ``found`` and ``-services`` entries of the multi-objective reward vector
        (:mod:`regret_search_env.env.multi_objective`), summed over the episode's steps.
        """
        if self.compiled:
            return self.state.found.copy(), self.state.served.copy()
        found = np.zeros((self.n_envs, self.n_robots), dtype=np.int64)
        served = np.zeros_like(found)
        for b, env in enumerate(self._envs):
            if env.search is None:
                continue
            for ev in env.history:
                for f in ev.finalised:
                    found[b, f.robot] += f.correct and f.declared_present
                for r in ev.services:
                    served[b, r] += 1
        return found, served

    def fatigues(self) -> NDArray[np.float64] | None:
        """``(B,)`` the human's fatigue in each episode now, ``None`` without a fatigue model."""
        if not self._has_fatigue:
            return None
        if self.compiled:
            return self.state.fatigue.copy()
        return np.array([env.fatigue for env in self._envs], dtype=np.float64)

    def action_masks(self) -> NDArray[np.int8]:
        """``(B, R, 2)`` int8: ``[1, 1]`` for a robot that decides, else ``[1, 0]``."""
        return _MASKS[self.statuses()]

    def statuses(self) -> NDArray[np.int64]:
        """``(B, R)`` each robot's :class:`~regret_search_env.core.state.RobotStatus` (a copy)."""
        if self.compiled:
            return self.state.status.copy()
        return np.stack([self._reference_state(env).status for env in self._envs])

    def cells(self) -> NDArray[np.int64]:
        """``(B, R)`` each robot's flat cell (a copy)."""
        if self.compiled:
            return self.state.cell.copy()
        return np.stack([self._reference_state(env).cell for env in self._envs])

    def metrics(self, episode: int) -> dict[str, float]:
        """Episode ``episode``'s metrics so far (those of ``env.metrics()``)."""
        b = check_int("episode", episode, low=0, high=self.n_envs - 1)
        self._require_started(b)
        if not self.compiled:
            return self._envs[b].metrics()
        view = EpisodeView(self.state, b, self._has_fatigue)
        return episode_metrics(view, self.config.service_rate)  # type: ignore[arg-type]

    def returns(self, episode: int) -> NDArray[np.float64]:
        """``(R,)`` episode ``episode``'s summed rewards so far."""
        b = check_int("episode", episode, low=0, high=self.n_envs - 1)
        self._require_started(b)
        if not self.compiled:
            return self._envs[b].returns()
        return self.state.returns[b].copy()

    def overtakes(self, episode: int) -> int:
        """Waiting robots placed behind a newcomer in episode ``episode``, summed over steps."""
        b = check_int("episode", episode, low=0, high=self.n_envs - 1)
        self._require_started(b)
        if not self.compiled:
            return sum(len(ev.overtaken) for ev in self._envs[b].history)
        return int(self.state.overtakes[b])

    def path_cells(self, episode: int, robot: int) -> list[int]:
        """The flat cells ``robot`` of episode ``episode`` has visited, in order."""
        b = check_int("episode", episode, low=0, high=self.n_envs - 1)
        r = check_int("robot", robot, low=0, high=self.n_robots - 1)
        self._require_started(b)
        if not self.compiled:
            return self._envs[b].path_cells(r)
        st = self.state
        return st.path[b, r, : st.path_len[b, r]].tolist()

    def local_costs(self, episode: int, robot: int) -> NDArray[np.float64]:
        """``(H W,)`` the planner's local costs of ``robot``'s cells in episode ``episode``."""
        b = check_int("episode", episode, low=0, high=self.n_envs - 1)
        r = check_int("robot", robot, low=0, high=self.n_robots - 1)
        self._require_started(b)
        if not self.compiled:
            return self._envs[b].local_costs(r)
        return self.state.local_cost[b, r].copy()

    def memory_bytes(self) -> int:
        """Bytes of the batch's arrays (state, planner tables, observations, work space)."""
        if not self.compiled:
            return 0
        memo = self.memo
        tables = sum(
            a.nbytes for a in (memo.values, memo.bound, memo.bound_cell, memo.links,
                               memo.previous, memo.valid, memo.scale)
        )  # fmt: skip
        return self.state.nbytes() + tables + self.obs.nbytes + 3 * self._next.nbytes

    def _reference_state(self, env: RegretSearchEnv) -> Any:
        """An environment's state, or a state of zeros before its first reset."""
        if env.search is not None:
            return env.search
        zeros = np.zeros(self.n_robots, dtype=np.int64)
        return _Zeros(status=zeros, cell=zeros)

    def _require_started(self, b: int) -> None:
        if not self._started[b]:
            import gymnasium

            raise gymnasium.error.ResetNeeded(f"call reset() before reading episode {b}")


class _Zeros:
    """Statuses and cells of an episode not started yet (the reference engine)."""

    def __init__(self, status: NDArray[np.int64], cell: NDArray[np.int64]) -> None:
        self.status, self.cell = status, cell


def _template(env: RegretSearchEnv) -> NDArray[np.float32]:
    """The constant part of the observations (``c_wrong`` and the sensors)."""
    from regret_search_env.env.observation import ObservationBuilder

    cfg = env.config
    return ObservationBuilder.constant_part(env.layout, cfg.c_wrong, cfg.sensors)


def _copy_env(env: RegretSearchEnv) -> RegretSearchEnv:
    """A new environment of ``env``'s configuration, station, ordering and world (box mode)."""
    copy = RegretSearchEnv(
        env.config, station=env.station_model, ordering=env.ordering, world=env.fixed_world
    )
    copy.plan_hook = env.plan_hook
    return copy
