"""Benchmarks: scripts that print figures measured in the same run (not timed tests)."""
