"""Benchmark commands (not tests): `python -m benchmarks.run --out DIR` runs every registered one."""
