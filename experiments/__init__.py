"""Command line, scenario suites, simulated bench, comparisons, benchmarks and figures."""
