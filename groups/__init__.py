"""The standard library of neurosim group types, one subpackage per family.

Importing this package registers its types; the engine loads it through the
``neurosim.groups`` entry point, exactly as it loads a lab's own package."""
from . import basic, entorhinal, io, motor, neocortex, place, ratslam, vision  # noqa: F401  (registers)
