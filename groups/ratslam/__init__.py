"""RatSLAM: local view cells, pose-cell attractor, experience map (OpenRatSLAM lineage,
St Lucia configuration; the RatSLAM of ``../shared/papers/004_2e60a4223700f367.txt``)."""
from . import experience_map, pose_cells, view_cells  # noqa: F401  (registers the group types)
