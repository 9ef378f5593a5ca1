# Context-based place cells (../shared/papers/002_6d8cf0c345f63bc2.txt, Fig. 2),
# shared base: the local vision pathway alone — the paper's LPMP baseline of
# experiment 2 with its rhotheta front end. A 360° RGB panorama (compass azimuths,
# `frame: world`) is cut into the camera's images (15 while stopped to learn,
# 7 while moving: `n_views`), each gives N_PoI = 5 points of interest (DoG of the
# Deriche gradient) → rhotheta descriptors (N_ρθ = 54) → landmarks l → ML (N_A = 5
# orientations) → places p (ρ_M = 0.33). Whenever no place reaches the vigilance v,
# the next panorama learns (signatures, places; novel fed back with delay 1).
# Tab. II defaults. Variants (small files over this one, `include`):
#   cxt_lp.yaml  contexts at the landmarks and at the places (the model)
#   cxt_l.yaml   contexts at the landmarks only      cxt_p.yaml  at the places only
#   stack_l.yaml gist descriptors concatenated to the landmark input
#   stack_p.yaml MG and ML concatenated for place recognition
#   cxt_gist.yaml the global pathway alone (experiment 1)
# scripts/context_variants.py runs them; tools/bench_context.py measures Cxt_LP.
network: cxt_base
doc: Context-based place cells, local pathway only (the LPMP baseline of experiment 2)
params:
  world: campus         # scripts use groups/io/world/cxt_abc.yaml (areas A, B, C)
  step: 0.93            # m between panoramas (d_learn, sect. V-A)
  width: 1500
  height: 240
  n_views: 15           # images per panorama (15 learning, 7 exploring)
  view_width: 440       # Tab. II view_W
  gist: none            # global descriptor (the variants: allprof, proflum, profcol, profgab)
  kappa: 4              # Tab. II κ
  alpha: 0.4            # Tab. II α (Deriche)
  dog_sigma1: 8.0       # Tab. II σ_DoG1, σ_DoG2
  dog_sigma2: 2.0
  n_poi: 5              # Tab. II N_PoI
  r_small: 10.0         # Tab. II r_small, r_big
  r_big: 64.0
  rhotheta: [18, 3]     # N_ρθ = 54 = 18 sectors × 3 rings
  n_a: 5                # Tab. II N_a
  sigma_azim: 30.0      # Tab. II σ_azim (deg)
  rho_m: 0.33           # Tab. II ρ_M
  n_cxt: 7              # Tab. II N_cxt
  vigilance: 0.8        # sect. VII-A
  gist_reuse: 1.0       # 1: a new signature for every image learned (the paper)
  landmark_reuse: 1.0
  gist_rt: 0.5          # gist recognition threshold RT_g: f^RT(g) = [g − RT_g]⁺/(1 − RT_g) (not in the paper;
                        # calibrated on cxt_abc, experiment 1: one value for the four descriptors)
  rt: 0.8               # landmark recognition threshold RT (not in the paper; calibrated on cxt_abc)
  interpretations: 1    # landmarks per PoI entering ML
  prune: 0.5            # W-W couples kept in a learned pattern: w > prune · max
  gists: 4096           # capacities
  landmarks: 16384
  contexts: 1024
  places: 1024
groups:
  robot:    {type: io.robot, params: {world: "${world}", trajectory: line, step: "${step}"}}
  camera:   {type: io.panorama, params: {world: "${world}", width: "${width}", height: "${height}", colour: true, frame: world}}
  views:
    type: place.cxt_views
    params: {n_views: "${n_views}", view_width: "${view_width}", descriptor: "${gist}", kappa: "${kappa}"}
  gradient: {type: vision.deriche_gradient, params: {alpha: "${alpha}", orientation: false}}
  focus:
    type: place.cxt_focus
    params: {sigma1: "${dog_sigma1}", sigma2: "${dog_sigma2}", n_poi: "${n_poi}", view_width: "${view_width}",
             inhibition_radius: 32.0}
  rhotheta: {type: vision.rhotheta, params: {radius: "${r_big}", r_small: "${r_small}", size: "${rhotheta}", wrap: true}}
  landmarks:
    type: place.cxt_landmarks
    size: "${landmarks}"
    params: {n_a: "${n_a}", sigma_azim: "${sigma_azim}", n_cxt: "${n_cxt}", reuse: "${landmark_reuse}",
             threshold: "${rt}", interpretations: "${interpretations}", gist_capacity: "${gists}"}
  places:
    type: place.cxt_categories
    size: "${places}"
    params: {rho_m: "${rho_m}", n_cxt: "${n_cxt}", vigilance: "${vigilance}", prune: "${prune}"}
  learn:    {type: place.learn_signal, params: {period: null}}
links:
  - {from: robot.pose, to: camera, role: pose}
  - {from: robot.time, to: camera, role: time}
  - {from: camera.image, to: views, role: image}
  - {from: camera.azimuth, to: views, role: azimuths}
  - {from: views.grey, to: gradient}
  - {from: gradient.magnitude, to: focus, role: image}
  - {from: views.centre, to: focus, role: centres}
  - {from: views.valid, to: focus, role: valid}
  - {from: camera.azimuth, to: focus, role: azimuths}
  - {from: gradient.magnitude, to: rhotheta, role: image}
  - {from: focus.points, to: rhotheta, role: points}
  - {from: rhotheta, to: landmarks, role: descriptors}
  - {from: focus.valid, to: landmarks, role: mask}
  - {from: focus.azimuth, to: landmarks, role: azimuth}
  - {from: focus.view, to: landmarks, role: view}
  - {from: landmarks.ww, to: places, role: in}
  - {from: places.novel, to: learn, role: novel, type: modulation, delay: 1}
  - {from: learn, to: landmarks, role: learn, type: modulation}
  - {from: learn, to: places, role: learn, type: modulation}
record: [robot.pose, places, places.winner, places.recruited, places.count, landmarks.count, landmarks.evaluated]
