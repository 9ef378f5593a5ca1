"""Motor groups: PerAc place–action association, homing."""
from . import perac  # noqa: F401  (imports register the types)
