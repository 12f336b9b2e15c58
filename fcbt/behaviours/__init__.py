"""The leaves of fcbt task trees (py_trees behaviours) and the ``track`` macro that composes them; importing this
package registers their node types.

A new leaf is one module here (its parameters, behaviour and ``register(MyLeaf.node_type(...))`` call) plus its
import line below.
"""

from fcbt.behaviours import checks, choose_demo, focus, gripper, measure, motion, search, servo, track  # noqa: F401  (each registers its node types)
from fcbt.behaviours.context import TaskContext

__all__ = ["TaskContext"]
