"""Benchmarks (not tests): each module has run() -> dict and prints a table when run."""
