"""The ``fcbt`` command line: one module per group of commands."""

from fcbt.cli.main import main

__all__ = ["main"]
