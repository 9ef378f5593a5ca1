"""The synthetic panoramic world: floor plans, ray-cast panoramas, a unicycle robot."""
