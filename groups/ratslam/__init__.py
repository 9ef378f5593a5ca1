"""RatSLAM: local view cells, pose-cell attractor, experience map (OpenRatSLAM lineage)."""
