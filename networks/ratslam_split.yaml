# RatSLAM split as on a robot: the camera and the template extraction on the
# robot's computer, the view cells, pose cells and experience map on a
# workstation. The same graph as ratslam.yaml, plus placement; synchronous runs
# give the same recordings as one process (tests/distributed/test_reference_split.py).
#   neurosim launch networks/ratslam_split.yaml --set 'range=[0, 200]'
include: ratslam.yaml
network: ratslam_split
placement:
  robot: [camera, template]
  workstation: [view, pose, map]
