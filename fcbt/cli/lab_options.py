"""The world options (``--world``, ``--seed``, ``--variation``, ``--sensor``): their defaults for a simulated world,
and on a lab's cell, where they set an emulated cell's world in place of its ``emulate`` section's and a real cell
refuses them."""

from __future__ import annotations

import dataclasses

from fcbt.errors import UsageError

SIM_WORLD_DEFAULTS = {"seed": 0, "variation": "default", "sensor": "ideal"}
"""A simulated world's settings where the command line gives none (a lab's cell keeps its own)."""


def with_emulation_options(lab, lab_path: str, given: dict[str, object]):
    """The lab with its emulated world's settings replaced by the options ``given`` (option name: value, only
    those on the command line); UsageError naming them for a real cell (no ``emulate`` section)."""
    if lab.emulate is None:
        if given:
            flags = ", ".join(f"--{name}" for name in given)
            raise UsageError(f"{flags} set an emulated world, and {lab_path} is a real cell (no emulate section)")
        return lab
    return dataclasses.replace(lab, emulate=dataclasses.replace(lab.emulate, **given))
