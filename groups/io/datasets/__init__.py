"""Loaders of the real recorded datasets, read in place from
:func:`neurosim.data.data_root` (``$NEUROSIM_DATA`` or ``../shared/data``).

Registered source groups: ``io.image_folder``, ``io.video``, ``io.nordland``,
``io.nordland_gps``, ``io.tuc_log``, ``io.kitti``, ``io.sussex_route``,
``io.g2o``. Plain parsers and ground-truth helpers (``read_g2o``,
``read_tuc_log``, ``same_place_frames``, …) live in the modules and are
re-exported here for the evaluation and experience-map code.
"""
from . import g2o, ground_truth, image_folder, kitti, nordland, sussex, tuc, video  # noqa: F401  (register)
from .g2o import PoseGraph, chain_poses, loop_edges, odometry_edges, read_g2o, se2_between, se2_compose, se2_inverse
from .ground_truth import (frame_ground_truth_matrix, headings_at, loop_truth, positions_at, revisits,
                           same_place_frames, same_place_metric)
from .kitti import read_kitti_calib, read_kitti_poses, read_kitti_sequence
from .nordland import align_season, season_frames, season_gps
from .nordland_gps import read_nordland_gps
from .sussex import read_sussex_route
from .tuc import read_tuc_log

__all__ = [
    "PoseGraph", "chain_poses", "loop_edges", "odometry_edges", "read_g2o", "se2_between", "se2_compose",
    "se2_inverse", "frame_ground_truth_matrix", "headings_at", "loop_truth", "positions_at", "revisits",
    "same_place_frames", "same_place_metric", "read_kitti_calib", "read_kitti_poses", "read_kitti_sequence",
    "align_season", "season_frames", "season_gps", "read_nordland_gps", "read_sussex_route", "read_tuc_log",
]
