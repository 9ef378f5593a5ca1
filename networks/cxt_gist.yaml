# The global vision pathway alone (../shared/papers/002_6d8cf0c345f63bc2.txt
# sect. VI, experiment 1): the images' global descriptor (proflum, profcol,
# profgab or allprof: `gist`) → gist signatures g (eq. 1) → MG (eq. 5) → place
# categories over MG (eq. 6), recruited under the vigilance v like the places of
# cxt_base.yaml (whose local pathway is the rhotheta case of the experiment).
network: cxt_gist
doc: Place categories from the global pathway alone (experiment 1 of the context paper)
params:
  world: campus
  step: 0.93
  width: 1500
  height: 240
  n_views: 15
  view_width: 440
  gist: allprof
  kappa: 4
  n_a: 5
  sigma_azim: 30.0
  rho_m: 0.33
  n_cxt: 7
  vigilance: 0.8
  gist_reuse: 1.0
  gist_rt: 0.5         # gist recognition threshold RT_g (not in the paper): with 0, every place is
                       # recognised everywhere (1 place); 0.5 makes the count grow with v for all four
                       # descriptors and stay below rhotheta (experiment 1 on cxt_abc, Fig. 4)
  prune: 0.5
  gists: 4096
  places: 1024
groups:
  robot:  {type: io.robot, params: {world: "${world}", trajectory: line, step: "${step}"}}
  camera: {type: io.panorama, params: {world: "${world}", width: "${width}", height: "${height}", colour: true, frame: world}}
  views:
    type: place.cxt_views
    params: {n_views: "${n_views}", view_width: "${view_width}", descriptor: "${gist}", kappa: "${kappa}"}
  gist:
    type: place.cxt_gist
    size: "${gists}"
    params: {n_a: "${n_a}", sigma_azim: "${sigma_azim}", n_cxt: "${n_cxt}", reuse: "${gist_reuse}",
             threshold: "${gist_rt}"}
  places:
    type: place.cxt_categories
    size: "${places}"
    params: {rho_m: "${rho_m}", n_cxt: "${n_cxt}", vigilance: "${vigilance}", prune: "${prune}"}
  learn:  {type: place.learn_signal}
links:
  - {from: robot.pose, to: camera, role: pose}
  - {from: robot.time, to: camera, role: time}
  - {from: camera.image, to: views, role: image}
  - {from: camera.azimuth, to: views, role: azimuths}
  - {from: views.gist, to: gist, role: descriptors}
  - {from: views.valid, to: gist, role: mask}
  - {from: views.azimuth, to: gist, role: azimuth}
  - {from: gist.ww, to: places, role: in}
  - {from: places.novel, to: learn, role: novel, type: modulation, delay: 1}
  - {from: learn, to: gist, role: learn, type: modulation}
  - {from: learn, to: places, role: learn, type: modulation}
record: [robot.pose, places, places.winner, places.recruited, places.count, gist.count]
