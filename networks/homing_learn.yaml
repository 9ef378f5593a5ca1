# The learning phase of networks/homing.yaml: LPMP place cells plus the PerAc
# place–action association, without the closed loop (the robot follows a
# route over the homing ring h0..h7 of the room, 1 m around the goal, and a
# place is learned at each: set learn_steps). Same groups and links as
# homing.yaml but the action link, so its learned state loads there
# (scripts/homing.py).
include: lpmp.yaml
network: homing_learn
doc: LPMP place cells learning place–action associations around a goal
params:
  goal: [2.5, 3.0]
  readout: winner
  speed: 0.3
groups:
  robot:
    params: {trajectory: places, places: [h0, h1, h2, h3, h4, h5, h6, h7], step: 0.05}
  goal:  {type: motor.goal_direction, params: {goal: "${goal}"}}
  perac: {type: motor.perac, params: {readout: "${readout}", speed: "${speed}"}}
links:
  - {from: robot.pose, to: goal, role: pose}
  - {from: ec, to: perac, role: places}
  - {from: ec.winner, to: perac, role: winner}
  - {from: goal.direction, to: perac, role: direction}
  - {from: learn, to: perac, role: learn, type: modulation}
record: [robot.pose, ec.winner, perac.action]
