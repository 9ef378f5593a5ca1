"""neurosim: YAML networks of neural groups for robot navigation, in the line of Promethe.

Describe → build → run: :func:`load_spec` turns a YAML file into a validated
:class:`NetworkSpec`; :func:`build` turns it into a :class:`Network` of groups and
links; :meth:`Network.run` steps it (threads, time scales, recording, checkpoints).
"""
import os

# numba's OpenMP threads (kernels with prange) sleep between parallel calls
# instead of spinning: a spinning pool steals the core that the prefetch thread,
# Zenoh or the other node of a two-process run needs (2-3x slower renders were
# measured next to it). Set OMP_WAIT_POLICY yourself to override.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

from .errors import BuildError, NeurosimError, SimulationError, SpecError, TransportError
from .group import EndOfData, Group, Input, InputInfo, Output, Port
from .params import Constraint, Param, ParamValues
from .registry import GROUPS, RULES, TOPOLOGIES, register_group, register_rule, register_topology

# The engine's own link types and learning rules, registered here and only here
# (the registry imports neither: no import circle; plugins come by entry point).
from . import learning, links  # noqa: E402,F401  isort: skip

__version__ = "0.1.0"

__all__ = [
    "BuildError", "NeurosimError", "SimulationError", "SpecError", "TransportError",
    "EndOfData", "Group", "Input", "InputInfo", "Output", "Port", "Param", "ParamValues", "Constraint",
    "GROUPS", "RULES", "TOPOLOGIES", "register_group", "register_rule", "register_topology",
    "__version__",
]
