# LPMP visual place cells (../shared/papers/000_561db3bc90fe481a.txt, Fig. 1):
# a panoramic camera → Deriche gradient → DoG focus points; for each focus point
# (one per iteration of the inner scale `explore`) a log-polar local view is
# recognised by the landmark neurons Pr, its azimuth and elevation by Ph θ / Ph φ,
# and PrPh merges what and where (max of the tensor product, STM); at the end of
# the exploration, EC-DG place cells compare the constellation with the learned
# ones. Places are learned on the `learn` signal (supervised steps, or the
# novelty of the previous step: set `vigilance` > 0 and link ec.novel → learn).
# Defaults: Tab. 1, Fig. 9 column (indoor room, 1500×240 panoramas, soft
# competition with 4 interpretations, no extended STM, ρ_L = 1), a 4.8 m line
# swept every 2 cm; scripts/place_fields.py, homing.py and lpmp_nordland.py set the experiments' variants.
network: lpmp
doc: LPMP visual place cells (Pr, Ph, PrPh, EC-DG) on the synthetic world
params:
  world: room
  step: 0.02            # m between panoramas (2 cm indoors, 10 cm outdoors)
  width: 1500           # Tab. 1 "Pano."
  height: 240
  alpha: 0.8            # Tab. 1 "Deriche"
  dog_sigma1: 3.0       # Tab. 1 "DoG σ1, σ2, size"
  dog_sigma2: 4.0
  dog_size: 15
  view: [32, 32]        # Tab. 1 X_l × Y_l
  radius: 40.0          # Tab. 1 "Radius"
  n_points: 20          # focus points explored per panorama
  rt: 0.7               # recognition threshold RT (not in Tab. 1; calibrated on the synthetic room)
  interpretations: 4    # Tab. 1 "Nb. Int."
  competition: soft
  rho1: 0.33            # Tab. 1 ρ1 (azimuth)
  rho2: 8.0             # Tab. 1 ρ2 (elevation)
  diffusion: linear     # Tab. 1 "G ρ"
  stm: 0                # Tab. 1 "δ:STM"
  rho_l: 1.0            # Tab. 1 ρ_L
  vigilance: 0.0
  learn_steps: [0]      # outer steps at which a place is learned
  landmarks: 4096       # capacities
  triplets: 8192
  places: 256
scales:
  explore: {repeat: 64, until: focus.done}
groups:
  robot:    {type: io.robot, params: {world: "${world}", trajectory: line, step: "${step}"}}
  camera:   {type: io.panorama, params: {world: "${world}", width: "${width}", height: "${height}"}}
  gradient: {type: vision.deriche_gradient, params: {alpha: "${alpha}", orientation: false}}  # only the magnitude is read
  learn:    {type: place.learn_signal, params: {steps: "${learn_steps}"}}
  focus:
    type: vision.dog_focus_points
    scale: explore
    params: {sigma1: "${dog_sigma1}", sigma2: "${dog_sigma2}", size: "${dog_size}",
             n_points: "${n_points}", inhibition_radius: "${radius}", border: 20}
  views:    {type: vision.log_polar_views, scale: explore, params: {size: "${view}", radius: "${radius}"}}
  pr:
    type: place.pr
    size: "${landmarks}"
    scale: explore
    params: {threshold: "${rt}", interpretations: "${interpretations}", competition: "${competition}"}
  ph_theta: {type: place.ph, size: 90, scale: explore, params: {rho: "${rho1}", diffusion: "${diffusion}"}}
  ph_phi:
    type: place.ph
    size: 15
    scale: explore
    params: {rho: "${rho2}", diffusion: "${diffusion}", range: [-30.0, 30.0], wrap: false}
  prph:     {type: place.prph, size: "${triplets}", scale: explore, params: {stm: "${stm}"}}
  ec:       {type: place.ec_dg, size: "${places}", params: {rho_l: "${rho_l}", vigilance: "${vigilance}"}}
links:
  - {from: robot.pose, to: camera, role: pose}
  - {from: robot.time, to: camera, role: time}
  - {from: camera.image, to: gradient}
  - {from: gradient.magnitude, to: focus, role: image}
  - {from: camera.azimuth, to: focus, role: azimuths}
  - {from: camera.elevation, to: focus, role: elevations}
  - {from: gradient.magnitude, to: views, role: image}
  - {from: focus.point, to: views, role: points}
  - {from: views, to: pr, role: view, type: one_to_all, weights: zeros, learning: one_shot}
  - {from: focus.azimuth, to: ph_theta, role: direction}
  - {from: focus.elevation, to: ph_phi, role: direction}
  - {from: pr, to: prph, role: landmarks}
  - {from: ph_theta, to: prph, role: azimuth}
  - {from: ph_phi, to: prph, role: elevation}
  - {from: [focus.point_valid], to: pr, role: valid, type: modulation}
  - {from: focus.point_valid, to: ph_theta, role: valid, type: modulation}
  - {from: focus.point_valid, to: ph_phi, role: valid, type: modulation}
  - {from: focus.point_valid, to: prph, role: valid, type: modulation}
  - {from: learn, to: pr, role: learn, type: modulation}
  - {from: learn, to: prph, role: learn, type: modulation}
  - {from: learn, to: ec, role: learn, type: modulation}
  - {from: prph, to: ec, role: in, type: one_to_all, weights: zeros,
     learning: {rule: binary_one_shot, threshold: 0.999}}
record: [robot.pose, ec, ec.winner, ec.recruited, pr.count, prph.count]
