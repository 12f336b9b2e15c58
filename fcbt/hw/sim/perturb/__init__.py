"""Perturbations of the simulated worlds, one module each, registered on import
(``fcbt.hw.sim.perturb.perturbation``); ``Perturber`` runs an episode's.

A new perturbation is one module here (its run and its ``register(Perturbation(...))`` call) plus its
import line below; the lines' order is the order perturbations are listed in.
"""

# isort: off
from fcbt.hw.sim.perturb import moved  # noqa: F401
from fcbt.hw.sim.perturb import slip  # noqa: F401
from fcbt.hw.sim.perturb import clutter  # noqa: F401
from fcbt.hw.sim.perturb import occluder  # noqa: F401
# isort: on
