# PerAc homing on LPMP place cells (../shared/papers/000_561db3bc90fe481a.txt,
# sect. 7, Figs. 13-14): places learned around a goal are each associated with
# the direction back to the goal (motor.perac, taught by motor.goal_direction
# in networks/homing_learn.yaml); in closed loop the winning place cell's
# action (or the population vector, readout: population) drives the robot
# (io.robot action mode, read with delay 1). Load the learned state of
# homing_learn.yaml (same groups and links but this action link) before
# running: scripts/homing.py does both phases.
include: homing_learn.yaml
network: homing
doc: PerAc homing driven by LPMP place cells in the synthetic room
params:
  learn_steps: []
groups:
  robot:
    params: {trajectory: action, action_mode: heading, speed: "${speed}", max_speed: "${speed}",
             start: [4.5, 3.0], heading: 90.0, max_steps: 200}
links:
  - {from: perac.action, to: robot, role: action, delay: 1}
record: [robot.pose, perac.action, ec.winner]
