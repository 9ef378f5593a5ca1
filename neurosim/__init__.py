"""neurosim: YAML networks of neural groups for robot navigation, in the line of Promethe.

Describe → build → run: :func:`load_spec` turns a YAML file into a validated
:class:`NetworkSpec`; :func:`build` turns it into a :class:`Network` of groups and
links; :meth:`Network.run` steps it (threads, time scales, recording, checkpoints).
"""
from .errors import BuildError, NeurosimError, SimulationError, SpecError, TransportError
from .group import EndOfData, Group, Input, InputInfo, Port
from .params import Param, ParamValues
from .registry import GROUPS, RULES, TOPOLOGIES, register_group, register_rule, register_topology

__version__ = "0.1.0"

__all__ = [
    "BuildError", "NeurosimError", "SimulationError", "SpecError", "TransportError",
    "EndOfData", "Group", "Input", "InputInfo", "Port", "Param", "ParamValues",
    "GROUPS", "RULES", "TOPOLOGIES", "register_group", "register_rule", "register_topology",
    "__version__",
]
