# Stack_L — stacking at the landmarks (../shared/papers/002_6d8cf0c345f63bc2.txt
# sect. VII-A): each PoI's rhotheta descriptor is concatenated with the global
# descriptor of its image as the input of the landmark categorisation; no
# contextual term anywhere.
include: cxt_base.yaml
network: stack_l
doc: Context-based place cells, stacking variant (descriptors concatenated at the landmarks, Stack_L)
params:
  gist: allprof
links:
  - {from: views.gist, to: landmarks, role: global}
