"""Motor groups: PerAc place–action association, homing."""
