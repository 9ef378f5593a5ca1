# LPMP with autonomous place recruitment: a place cell is recruited whenever no
# learned cell reaches the vigilance (../shared/papers/000_561db3bc90fe481a.txt
# sect. 2.3: places paving the environment). EC-DG's novelty at the end of one
# exploration is fed back (delay 1) into the learn signal, so the next panorama
# learns its landmarks, triplets and place cell together.
include: lpmp.yaml
network: lpmp_vigilance
doc: LPMP place cells recruited under a vigilance threshold
params:
  vigilance: 0.5
  learn_steps: []
links:
  - {from: ec.novel, to: learn, role: novel, type: modulation, delay: 1}
