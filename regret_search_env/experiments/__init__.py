"""Layer 5, experiments: the benchmark and the paper's reproduction, claims, calibration, fatigue.

* :mod:`~regret_search_env.experiments.bench`: :class:`.BenchSpec` and :func:`.run_bench`,
  many teams over many paired worlds, resumable (``regret-search bench`` / ``reproduce``);
* :mod:`~regret_search_env.experiments.claims`: paired 95% intervals and the paper's claims
  (docs/model.md, section 9);
* :mod:`~regret_search_env.experiments.fatigue`: early against late episodes of a tiring
  human;
* :mod:`~regret_search_env.experiments.calibrate`: the search behind the ``calibrated``
  preset.

Built on the library's public API; nothing in layers 1-4 imports it.
"""
