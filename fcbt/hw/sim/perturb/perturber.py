"""The perturbations of one episode together: each drawn from its own generator seeded from the episode's
seed and its name (so that adding one leaves the others' draws alone), the extra boxes they need, and every
event they made."""

from __future__ import annotations

import zlib
from typing import TYPE_CHECKING

import numpy as np

from fcbt.hw.sim.perturb.perturbation import PerturbationEvent, perturbation_named

if TYPE_CHECKING:
    from fcbt.hw.sim.robosuite_iiwa import RobosuiteIIWA

SETTLE_STEPS = 2


class Perturber:
    """The named perturbations (``fcbt.hw.sim.perturb``) of the episode of ``seed``."""

    def __init__(self, names: tuple[str, ...], seed: int) -> None:
        self.perturbations = tuple(perturbation_named(name) for name in names)
        self._runs = [
            perturbation.start(np.random.default_rng([seed, zlib.crc32(perturbation.name.encode())]))
            for perturbation in self.perturbations
        ]
        self.events: list[PerturbationEvent] = []

    @property
    def extras(self) -> tuple[str, ...]:
        """The extra boxes the scene must hold from the reset."""
        return tuple(name for perturbation in self.perturbations for name in perturbation.extras)

    def at_reset(self, robot: RobosuiteIIWA) -> list[PerturbationEvent]:
        """Change the freshly reset world (then let it settle, if anything changed); what was changed."""
        events = [event for run in self._runs for event in run.at_reset(robot)]
        if events:
            robot.hold(SETTLE_STEPS)
        self.events.extend(events)
        return events

    def on_tick(self, robot: RobosuiteIIWA, tick: int, focus: str) -> list[PerturbationEvent]:
        """After a tick: whatever the perturbations change now, with ``focus`` the object the tree works on."""
        events = [event for run in self._runs for event in run.on_tick(robot, tick, focus)]
        self.events.extend(events)
        return events
