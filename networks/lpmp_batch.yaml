# LPMP visual place cells, batch form: the same model as networks/lpmp.yaml
# (../shared/papers/000_561db3bc90fe481a.txt) with the focus points of a
# panorama processed as one batch in a single outer step instead of one per
# iteration of the inner scale: vision.log_polar_views on all the points,
# place.pr_batch, place.ph on the batch of directions, place.prph exploring the
# rows in saliency order. It gives the same place-cell activities
# (tests/place/test_lpmp_integration.py) and is faster: no per-point scheduling,
# and each landmark prototype is read once per panorama.
# Same network parameters as lpmp.yaml.
network: lpmp_batch
doc: LPMP visual place cells, focus points processed as one batch per panorama
params:
  world: room
  step: 0.02
  width: 1500
  height: 240
  alpha: 0.8
  dog_sigma1: 3.0
  dog_sigma2: 4.0
  dog_size: 15
  view: [32, 32]
  radius: 40.0
  n_points: 20
  rt: 0.7
  interpretations: 4
  competition: soft
  rho1: 0.33
  rho2: 8.0
  diffusion: linear
  stm: 0
  rho_l: 1.0
  vigilance: 0.0
  learn_steps: [0]
  landmarks: 4096
  triplets: 8192
  places: 256
groups:
  robot: {params: {step: '${step}', trajectory: line, world: '${world}'}, type: io.robot}
  camera: {params: {height: '${height}', width: '${width}', world: '${world}'}, type: io.panorama}
  gradient: {params: {alpha: '${alpha}', orientation: false}, type: vision.deriche_gradient}
  learn: {params: {steps: '${learn_steps}'}, type: place.learn_signal}
  focus: {params: {border: 20, inhibition_radius: '${radius}', n_points: '${n_points}', sigma1: '${dog_sigma1}', sigma2: '${dog_sigma2}', size: '${dog_size}'}, type: vision.dog_focus_points}
  views: {params: {radius: '${radius}', size: '${view}'}, type: vision.log_polar_views}
  pr: {params: {competition: '${competition}', interpretations: '${interpretations}', threshold: '${rt}'}, size: '${landmarks}', type: place.pr_batch}
  ph_theta: {params: {diffusion: '${diffusion}', rho: '${rho1}'}, size: 90, type: place.ph}
  ph_phi: {params: {diffusion: '${diffusion}', range: [-30.0, 30.0], rho: '${rho2}', wrap: false}, size: 15, type: place.ph}
  prph: {params: {stm: '${stm}'}, size: '${triplets}', type: place.prph}
  ec: {params: {rho_l: '${rho_l}', vigilance: '${vigilance}'}, size: '${places}', type: place.ec_dg}
links:
  - {from: robot.pose, role: pose, to: camera}
  - {from: robot.time, role: time, to: camera}
  - {from: camera.image, to: gradient}
  - {from: gradient.magnitude, role: image, to: focus}
  - {from: camera.azimuth, role: azimuths, to: focus}
  - {from: camera.elevation, role: elevations, to: focus}
  - {from: gradient.magnitude, role: image, to: views}
  - {from: focus.points, role: points, to: views}
  - {from: views, role: views, to: pr}
  - {from: focus.point_azimuths, role: direction, to: ph_theta}
  - {from: focus.point_elevations, role: direction, to: ph_phi}
  - {from: pr, role: landmarks, to: prph}
  - {from: ph_theta, role: azimuth, to: prph}
  - {from: ph_phi, role: elevation, to: prph}
  - {from: focus.valid, role: mask, to: pr}
  - {from: focus.valid, role: mask, to: prph}
  - {from: learn, role: learn, to: pr, type: modulation}
  - {from: learn, role: learn, to: prph, type: modulation}
  - {from: learn, role: learn, to: ec, type: modulation}
  - {from: prph, learning: {rule: binary_one_shot, threshold: 0.999}, role: in, to: ec, type: one_to_all, weights: zeros}
record: [robot.pose, ec, ec.winner, ec.recruited, pr.count, prph.count]
