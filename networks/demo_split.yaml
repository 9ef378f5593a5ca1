# The demo network split over two processes: the same graph, plus placement.
include: demo.yaml
network: demo_split
placement:
  sensor: [points]
  brain: [protos, winner, trace]
