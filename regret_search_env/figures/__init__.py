"""Layer 5, figures: the Pareto front, the station's line, a planned path, fatigue, a GIF.

One module per figure, so that expensive episodes are run once and figures can be redrawn
(or restyled) from saved results:

* **Recorders** (:mod:`~regret_search_env.figures.recording`) run one episode and keep only
  what a figure needs, as plain JSON-serialisable dicts and lists (``json.dump`` works on
  them unchanged): :func:`record_queue_timeline` (the station's ordered line at every step,
  docs/model.md sections 5-6) and :func:`record_path` (a snapshot of one robot's planning
  problem, section 7).
* **Figures** take such dicts (or the benchmark's summary rows) and write a PNG:
  :func:`plot_pareto` (objects found against human services, section 9; ``pareto``),
  :func:`plot_queue_timeline` (the line's evolution, like the waiting-line figure of the
  paper; ``timeline``), :func:`plot_path` (expected local cost, visited cells, the path so
  far and the plan to the horizon's end, like the paper's path-planning figure; ``path``)
  and :func:`plot_fatigue_trend` (request rate, line length and risk attitude over one
  episode with a tiring human, from
  :func:`regret_search_env.experiments.fatigue.summarise_fatigue`; ``fatigue``) and
  :func:`plot_choices` (the paired effects of the modelling choices; ``choices``); the
  other studies' figures: :func:`plot_factorial` (the robots x station teams;
  ``factorial``), :func:`plot_planners` (the path planners against the DP; ``planners``),
  :func:`plot_robustness` (the claims' outcomes over parameter sets; ``robustness``),
  :func:`plot_front` (the expected-value curve over its decision cost, the regret presets
  and baselines against it; ``front``), :func:`plot_sensitivity` (regret - ev heat maps
  over human-cost slope x sensor accuracy; ``sensitivity``).

:func:`record_gif` (``gif``) renders a whole episode (``render_mode="rgb_array"``) to an
animated GIF. Everything draws on matplotlib's Agg canvas through
:class:`~matplotlib.figure.Figure` objects, never ``pyplot``: no display is needed and no
global figure state is touched, so the functions are safe in tests, scripts and worker
processes. Colours, markers and the output-path check are shared
(:mod:`~regret_search_env.figures.common`).
"""

from regret_search_env.figures.choices import plot_choices
from regret_search_env.figures.common import SCENARIO_MARKERS, TEAM_COLOURS, check_writable_file
from regret_search_env.figures.factorial import plot_factorial
from regret_search_env.figures.fatigue import plot_fatigue_trend
from regret_search_env.figures.front import plot_front
from regret_search_env.figures.gif import record_gif
from regret_search_env.figures.pareto import plot_pareto
from regret_search_env.figures.path import plot_path
from regret_search_env.figures.planners import plot_planners
from regret_search_env.figures.recording import record_path, record_queue_timeline
from regret_search_env.figures.robustness import plot_robustness
from regret_search_env.figures.sensitivity import plot_sensitivity
from regret_search_env.figures.timeline import plot_queue_timeline

__all__ = [
    "SCENARIO_MARKERS",
    "TEAM_COLOURS",
    "check_writable_file",
    "plot_choices",
    "plot_factorial",
    "plot_fatigue_trend",
    "plot_front",
    "plot_pareto",
    "plot_path",
    "plot_planners",
    "plot_queue_timeline",
    "plot_robustness",
    "plot_sensitivity",
    "record_gif",
    "record_path",
    "record_queue_timeline",
]
