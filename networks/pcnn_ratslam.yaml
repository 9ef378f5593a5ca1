# PCNN–CANN (../shared/papers/004_2e60a4223700f367.txt): RatSLAM whose view template
# is made from the PCNN time matrix (vision.pcnn, eqs. 3–8, the paper's g, q, f, W)
# instead of the raw image; everything else as networks/ratslam.yaml (OpenRatSLAM
# St Lucia configuration), so that the two differ only in the template.
schema_version: 1
include: ratslam.yaml
network: pcnn_ratslam
doc: PCNN–CANN — PCNN time matrix as RatSLAM's view template
params:
  view_source: pcnn
groups:
  pcnn: {type: vision.pcnn}
links:
  - {from: camera.image, to: pcnn, role: image}
