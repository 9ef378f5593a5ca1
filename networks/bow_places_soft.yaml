# Bag-of-words place cells with soft competition in the what group: each
# landmark feeds the merging matrix through its W = 4 most active what neurons
# above a threshold (as LPMP's Pr, ../shared/papers/000_561db3bc90fe481a.txt
# sect. 4), instead of the detected one only (the paper,
# ../shared/papers/001_396ed065013e9bba.txt section IV-F). Against the paper's
# stated weakness: a landmark seen from a slightly displaced position may be
# best matched by another what neuron; its own neuron still enters the matrix.
# W and the threshold are ours (LPMP's Tab. 1 "Nb. Int." = 4; thresholds 0.5,
# 0.7, 0.8 and W = 2, 4, 8 compared on grid9 with scripts/bow_places.py: W
# matters, the threshold little below 0.8).
network: bow_places_soft
doc: Bag-of-words place cells with soft competition (W best what neurons) in grid9
include: bow_places.yaml
params:
  competition: soft
  interpretations: 4
  what_threshold: 0.7
