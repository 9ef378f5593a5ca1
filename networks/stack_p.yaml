# Stack_P — stacking at the places (../shared/papers/002_6d8cf0c345f63bc2.txt
# sect. VII-A): the gist signatures and MG are computed separately (no contextual
# term) and the two W-W maps MG and ML are concatenated for place recognition.
include: cxt_base.yaml
network: stack_p
doc: Context-based place cells, stacking variant (MG and ML concatenated at the places, Stack_P)
params:
  gist: allprof
groups:
  gist:
    type: place.cxt_gist
    size: "${gists}"
    params: {n_a: "${n_a}", sigma_azim: "${sigma_azim}", n_cxt: "${n_cxt}", reuse: "${gist_reuse}",
             threshold: "${gist_rt}"}
links:
  - {from: views.gist, to: gist, role: descriptors}
  - {from: views.valid, to: gist, role: mask}
  - {from: views.azimuth, to: gist, role: azimuth}
  - {from: learn, to: gist, role: learn, type: modulation}
  - {from: gist.ww, to: places, role: in}
record: [gist.count]
