# A tour of the network format (checked by tests/engine/test_examples.py).
schema_version: 1                 # optional; the version of this format
network: tour                     # a name (letters, digits, _)
doc: Clustering of the points seen during an inner loop, then competition
params:                           # network parameters: --set vigilance=0.9
  vigilance: 0.85
  dims: 8
scales:                           # inner time scales (Promethe's échelles)
  explore: {repeat: 20, until: ticks.done}
groups:
  ticks:  {type: basic.counter, scale: explore, params: {period: 5}}
  points: {type: basic.clusters, size: "${dims}", scale: explore, params: {clusters: 6, sigma: 0.02}}
  protos: {type: basic.prototypes, size: 64, scale: explore, params: {vigilance: "${vigilance}"}}
  winner: {type: basic.wta, params: {threshold: 0.0}}
  trace:  {type: basic.leaky, every: 2, params: {tau: 5.0}}
  vig:    {type: basic.constant, params: {value: 0.9}}
links:
  - {from: points, to: protos, type: one_to_all, weights: zeros, learning: one_shot}
  - {from: vig, to: protos, role: vigilance, type: modulation}   # a scalar signal
  - {from: protos, to: winner}                                    # passthrough
  - {from: winner.out, to: trace, type: one_to_one}
  - {from: trace, to: trace, type: one_to_one, weights: 0.5, delay: 1}   # feedback
record: [points.label, protos, winner.winner]   # or {protos: {every: 10}}
placement:                        # which process runs which groups (Zenoh)
  robot: [ticks, points]
  brain: [protos, winner, trace, vig]
