# RatSLAM, OpenRatSLAM lineage with its St Lucia configuration (30×30×36 pose cells,
# 60×10 templates, match threshold 0.085, shift ±5, injection 0.15, experience
# threshold 1.0, correction 0.5, 20 relaxation loops): the "traditional RatSLAM" of
# ../shared/papers/004_2e60a4223700f367.txt, on the Nordland railway frames with
# the GPS odometry (io.nordland.delta: Δs m, Δθ rad per frame, so dt = 1).
# networks/pcnn_ratslam.yaml is the PCNN–CANN variant (the PCNN time matrix as template).
schema_version: 1
network: ratslam
doc: RatSLAM (OpenRatSLAM St Lucia settings) — view templates → local view cells → pose cells ← odometry → experience map
params:
  season: summer          # Nordland season played
  range: null             # [start, stop) frames of the season (null: all 1,788)
  patch_normalise: 2      # vision.template patch radius (OpenRatSLAM vt_patch_normalise; 0: plain block means)
  threshold: 0.085        # view-cell match threshold σ_th (vt_match_threshold)
  shift: 5                # columns searched each way (vt_shift_match)
  templates: 10000        # view-cell capacity
  dim_xy: 30              # pose cells along x, y (pc_dim_xy)
  dim_th: 36              # pose cells along θ (pc_dim_th)
  cell_size: 100.0        # metres per pose cell: Nordland frames are 10 s (≈ 100–300 m) apart
  inject_energy: 0.15     # pc_vt_inject_energy
  exp_threshold: 1.0      # exp_delta_pc_threshold (cells)
  correction: 0.5         # exp_correction
  loops: 20               # exp_loops
  view_source: camera.image   # what the template is made from (the PCNN variant: pcnn)
groups:
  camera:   {type: io.nordland, params: {season: "${season}", range: "${range}"}}
  template: {type: vision.template, params: {size: [60, 10], patch_normalise: "${patch_normalise}"}}
  view:     {type: ratslam.view_cells, size: "${templates}", params: {threshold: "${threshold}", shift: "${shift}"}}
  pose:
    type: ratslam.pose_cells
    params: {dim_xy: "${dim_xy}", dim_th: "${dim_th}", cell_size: "${cell_size}",
             inject_energy: "${inject_energy}", max_templates: "${templates}"}
  map:
    type: ratslam.experience_map
    params: {threshold: "${exp_threshold}", correction: "${correction}", loops: "${loops}",
             dim_xy: "${dim_xy}", dim_th: "${dim_th}"}
links:
  - {from: "${view_source}", to: template, role: image}
  - {from: template, to: view, role: view}
  - {from: camera.delta, to: pose, role: odometry}
  - {from: view.id, to: pose, role: template}
  - {from: view.rel_rad, to: pose, role: rel_rad}
  - {from: camera.delta, to: map, role: odometry}
  - {from: pose.pose, to: map, role: pose}
  - {from: view.id, to: map, role: template}
  - {from: view.rel_rad, to: map, role: rel_rad}
record: [camera.frame, camera.pose, view.id, view.new, view.best, view.difference, pose.pose, pose.energy,
         map.current, map.pose, map.action]
