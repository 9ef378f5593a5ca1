# PCNN–RatSLAM with the PCNN's linking term switched off (W = 0 in eq. 3): each
# neuron integrates its own pixel only. With the paper's W (weights summing to
# 6.8, no linking-strength factor) a few spikes set off waves that wash out the
# intensity in the time matrix: on Nordland the winter→summer nearest-frame hit
# rate within ±2 frames is 0.029 with the paper's W, 0.103 with W = 0 (the plain
# template's too); on world-night F1 0.867 vs 0.905 (scripts/ratslam_eval.py).
schema_version: 1
include: pcnn_ratslam.yaml
network: pcnn_ratslam_nolink
doc: PCNN–CANN without PCNN linking (W = 0) — the ablation of the linking term
groups:
  pcnn: {type: vision.pcnn, params: {w: [0, 0, 0, 0, 0, 0, 0, 0, 0]}}
