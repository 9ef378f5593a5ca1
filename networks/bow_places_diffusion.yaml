# Bag-of-words place cells with a wider lateral diffusion in the where group
# (σ = 3 spacings instead of one): a landmark whose azimuth moved by a few
# degrees when the robot is displaced keeps most of its what x where entry
# (../shared/papers/001_396ed065013e9bba.txt section IV-E and V-B: "the
# limitation comes from ... the management of the lateral diffusion").
network: bow_places_diffusion
doc: Bag-of-words place cells with a wide where diffusion in grid9
include: bow_places.yaml
params:
  where_sigma: 120.0
