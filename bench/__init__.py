"""Benchmark and measurement commands (``python -m bench.<name>`` from the repository root)."""
