# Cxt_LP — the context-based model (../shared/papers/002_6d8cf0c345f63bc2.txt
# Fig. 2, sect. IV): the global pathway (gist signatures g, MG, contexts c) over
# the local one of cxt_base.yaml; the N_cxt best gist signatures of each image
# contextualise its landmarks (eq. 3), the N_cxt best contexts the places (eq. 7).
# Only the landmarks and places linked to them are computed: constant cost.
include: cxt_base.yaml
network: cxt_lp
doc: Context-based place cells (Cxt_LP), contexts at the landmarks and at the places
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
  contexts:
    type: place.cxt_categories
    size: "${contexts}"
    params: {rho_m: "${rho_m}", n_cxt: "${n_cxt}", vigilance: "${vigilance}", prune: "${prune}",
             context_capacity: "${contexts}"}
links:
  - {from: views.blocks, to: gist_views, role: blocks}
  - {from: views.centre, to: gist_views, role: centres}
  - {from: views.valid, to: gist_views, role: valid}
  - {from: gist_views, to: gist, role: descriptors}
  - {from: views.valid, to: gist, role: mask}
  - {from: views.azimuth, to: gist, role: azimuth}
  - {from: gist.ww, to: contexts, role: in}
  - {from: learn, to: gist, role: learn, type: modulation}
  - {from: learn, to: contexts, role: learn, type: modulation}
  - {from: gist.top, to: landmarks, role: context}
  - {from: gist.top_value, to: landmarks, role: context_value}
  - {from: contexts.top, to: places, role: context}
record: [gist.count, contexts.count, places.evaluated]
