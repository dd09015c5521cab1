"""Studies: questions a reviewer asks of the results, each one command (``regret-search study``).

Every study is a set of resumable benches (:func:`~regret_search_env.experiments.bench.run_bench`)
on the evaluation seeds (:mod:`~regret_search_env.experiments.seeds`) inside its ``--out``
directory, one per configuration it compares, and writes ``summary.json``, ``table.md`` and a
figure beside them. Differences are paired per seed with 95% intervals.

* :mod:`~regret_search_env.experiments.studies.choices`: every modelling choice of the model
  switched to its alternative, and what that does to the headline figures of the
  expected-value and regret teams.
* :mod:`~regret_search_env.experiments.studies.factorial`: robots {regret, ev} x station
  {regret, ev}; the main effects, the interaction, and which factor produces each claim.
* :mod:`~regret_search_env.experiments.studies.planners`: the DP path planner against the DP
  without revisits, greedy and lawnmower; the path claims re-checked for each.
* :mod:`~regret_search_env.experiments.studies.robustness`: every paper claim over a Latin
  hypercube of regret parameter sets in the calibration's box: the share of sets per outcome.
* :mod:`~regret_search_env.experiments.studies.front`: the expected-value team's curve in the
  (human services, objects found) plane as its decision ``c_w`` varies, and whether it passes
  above the regret presets and the baselines.
* :mod:`~regret_search_env.experiments.studies.sensitivity`: regret - ev over a grid of the
  human-cost slope x the sensor accuracy, and where risk-averse turns risk-seeking.

The shared machinery is :mod:`~regret_search_env.experiments.studies.common`. The package
imports nothing itself, so the command line can list the studies' options without loading
the benchmark.
"""
