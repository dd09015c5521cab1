"""Layer 5, perf: benchmarks that print figures (``regret-search perf TARGET``).

Each module (``station``, ``env``, ``planner``, ``scaling``) has ``measure(quick=)``,
returning a JSON-able dict, and ``report(results, console)``, printing its tables.
"""
