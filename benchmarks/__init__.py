"""Benchmarks of the bench (``python -m benchmarks.bench [--quick]``): figures, never tests."""
