# Cxt_L — contextualisation at the landmarks only (../shared/papers/002_6d8cf0c345f63bc2.txt
# sect. VII-A): the N_cxt best gist signatures of each image gate and weight its
# landmarks (eq. 3); the places read ML without a contextual term.
include: cxt_base.yaml
network: cxt_l
doc: Context-based place cells, contexts at the landmarks only (Cxt_L)
params:
  gist: allprof
groups:
  # the descriptors in a group of their own (the same numbers as views computing them),
  # so that prefetch's worker can take the camera, the cut and the gradient, and the main
  # thread the descriptors (see place.cxt_gist_views)
  views: {params: {descriptor: none, blocks: true}}
  gist_views:
    type: place.cxt_gist_views
    params: {view_width: "${view_width}", descriptor: "${gist}", kappa: "${kappa}"}
  gist:
    type: place.cxt_gist
    size: "${gists}"
    params: {n_a: "${n_a}", sigma_azim: "${sigma_azim}", n_cxt: "${n_cxt}", reuse: "${gist_reuse}",
             threshold: "${gist_rt}"}
links:
  - {from: views.blocks, to: gist_views, role: blocks}
  - {from: views.centre, to: gist_views, role: centres}
  - {from: views.valid, to: gist_views, role: valid}
  - {from: gist_views, to: gist, role: descriptors}
  - {from: views.valid, to: gist, role: mask}
  - {from: views.azimuth, to: gist, role: azimuth}
  - {from: learn, to: gist, role: learn, type: modulation}
  - {from: gist.top, to: landmarks, role: context}
  - {from: gist.top_value, to: landmarks, role: context_value}
record: [gist.count]
