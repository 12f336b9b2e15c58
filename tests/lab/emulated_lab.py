"""Lab files for the emulated cell, written for a test: the shipped emulated lab with faults or another
motion mode."""

from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[2]
EMULATED_LAB = ROOT / "labs" / "emulated.yaml"


def emulated_lab(folder: Path, faults: dict | None = None, **arm) -> Path:
    """``folder/lab.yaml``: the shipped emulated lab, its ``emulate.faults`` and ``arm`` values changed."""
    lab = yaml.safe_load(EMULATED_LAB.read_text())
    lab["arm"].update(arm)
    if faults:
        lab["emulate"]["faults"] = faults
    path = folder / "lab.yaml"
    path.write_text(yaml.safe_dump(lab))
    return path
