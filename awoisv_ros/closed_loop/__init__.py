"""Offline closed loop (controller vs truth plant), the paper's cases, benchmarks, tube synthesis."""
