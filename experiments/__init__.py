"""Command line, scenario suites, simulated bench, comparisons, benchmarks and figures.

A package of modules, imported by name (``experiments.scenarios``, ``experiments.cli``, ...).
"""

__all__: list[str] = []
