"""The perturbation registry: a change to a simulated world during an episode is one ``Perturbation``
declaration, registered by its module, found by name; ``PerturbationEvent`` is one change it made.

The built-in perturbations are the modules of this package (importing any part of it registers them).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Protocol

import numpy as np

from fcbt.errors import FcbtError

if TYPE_CHECKING:
    from fcbt.hw.sim.robosuite_iiwa import RobosuiteIIWA


class UnknownPerturbationError(FcbtError, ValueError):
    """No perturbation of that name is registered."""


class PerturbationRegistryError(FcbtError):
    """A perturbation could not be registered (a second one of the same name)."""


@dataclass(frozen=True)
class PerturbationEvent:
    """One change a perturbation made to the world: the tick after which it was made (0: at the reset), its
    kind, the body it changed (a MuJoCo body name) and what it did (``details``: displacements in metres and
    degrees, sizes, colours, what it hid)."""

    tick: int
    kind: str
    object: str
    details: dict = field(default_factory=dict)

    def as_record(self) -> dict:
        """The event as the episode record and the run log keep it."""
        return {"tick": self.tick, "kind": self.kind, "object": self.object, **self.details}


class PerturbationRun(Protocol):
    """One perturbation in one episode, its random choices already drawn from the episode's seed."""

    def at_reset(self, robot: RobosuiteIIWA) -> list[PerturbationEvent]:
        """Change the freshly reset world (before the first tick); what was changed."""
        ...

    def on_tick(self, robot: RobosuiteIIWA, tick: int, focus: str) -> list[PerturbationEvent]:
        """After tick ``tick``, with ``focus`` the object the tree works on (a demo mask name, which is the
        world's body name): change the world if it is time to; what was changed."""
        ...


@dataclass(frozen=True)
class Perturbation:
    """One kind of change to a simulated world during an episode.

    name: what ``--perturb`` takes. description: what it does, in a sentence. extras: the names of the extra
    boxes it needs in the scene from the reset (``TableWorld.extras``). start: ``rng -> PerturbationRun``,
    one episode's run of it, drawing its random choices from ``rng`` (seeded from the episode's seed).
    """

    name: str
    description: str
    start: Callable[[np.random.Generator], PerturbationRun]
    extras: tuple[str, ...] = ()


_PERTURBATIONS: dict[str, Perturbation] = {}


def register(perturbation: Perturbation) -> Perturbation:
    """Add a perturbation; a second one of the same name is an error."""
    existing = _PERTURBATIONS.get(perturbation.name)
    if existing is not None and existing != perturbation:
        raise PerturbationRegistryError(f"perturbation {perturbation.name!r} is registered twice")
    _PERTURBATIONS[perturbation.name] = perturbation
    return perturbation


def perturbation_names() -> list[str]:
    """The registered perturbations' names, in registration order."""
    return list(_PERTURBATIONS)


def perturbation_named(name: str) -> Perturbation:
    """The perturbation called ``name``; ``UnknownPerturbationError`` naming the known ones if there is none."""
    if name not in _PERTURBATIONS:
        raise UnknownPerturbationError(
            f"unknown perturbation {name!r}; perturbations: {', '.join(_PERTURBATIONS)} (or none)"
        )
    return _PERTURBATIONS[name]


def parse_perturbations(text: str) -> tuple[str, ...]:
    """The perturbations named in ``text`` (comma-separated; "" or "none": none), each checked, in the
    registry's order and once each, so that one set of perturbations has one spelling."""
    names = [name.strip() for name in text.split(",") if name.strip() and name.strip() != "none"]
    for name in names:
        perturbation_named(name)
    return tuple(name for name in _PERTURBATIONS if name in names)
