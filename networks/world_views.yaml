# The default network: a robot sweeps a line across the synthetic room
# (groups/io/world, `room`), its panoramic camera feeds RatSLAM-style view
# templates (OpenRatSLAM preprocessing), and a layer of view cells recruits one
# cell per new view under a vigilance threshold (one-shot learning).
# `neurosim run` runs it to the end of the sweep; `neurosim plot RUN_DIR` shows
# the view cells firing along the line.
network: world_views
doc: View cells recruited one-shot along a line in the synthetic room
params:
  world: room
  vigilance: 0.9
  step: 0.05
groups:
  robot:    {type: io.robot, params: {world: "${world}", trajectory: line, step: "${step}"}}
  camera:   {type: io.panorama, params: {world: "${world}", width: 360, height: 60}}
  template: {type: vision.template, params: {size: [72, 12], patch_normalise: 2}}
  views:    {type: basic.prototypes, size: 200, params: {vigilance: "${vigilance}"}}
links:
  - {from: robot.pose, to: camera, role: pose}
  - {from: robot.time, to: camera, role: time}
  - {from: camera.image, to: template}
  - {from: template, to: views, type: one_to_all, weights: zeros, learning: one_shot}
record: [robot.pose, views, views.winner, views.recruited]
