"""Layer 5: what researchers run. Benchmarks, reproduction, training, plots and the CLI.

Everything here composes the library's public API; nothing in ``regret_search_env``
imports from this package.
"""
