# Bag-of-words place cells with soft competition in the what group (W = 4 best
# what neurons above a threshold, bow_places_soft.yaml) and place cells that
# average the best half of their learned entries (ρ_L = 0.5, the occlusion-
# robust mean of LPMP, ../shared/papers/000_561db3bc90fe481a.txt sect. 6 eq. 5).
# From a position displaced by a few cm the landmarks are re-clustered: their
# histograms no longer match the learned ones exactly (a_j ~ 0.85), some lose
# the what competition (soft competition gives them back) and some are not
# seen as such at all (ρ_L ignores the worst half). scripts/bow_places.py
# measures it against the paper's model (../shared/papers/001_396ed065013e9bba.txt).
network: bow_places_soft_rho
doc: Bag-of-words place cells, soft competition and rho_L = 0.5, in grid9
include: bow_places_soft.yaml
params:
  rho_l: 0.5
