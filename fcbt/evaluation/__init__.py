"""Evaluation: batch runs over seeded worlds, tree-level regression specs, the pytest plugin."""
