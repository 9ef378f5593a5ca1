# A small demo that runs anywhere in a second: a stream of points from a few
# clusters is learned online by vigilance-gated prototype recruitment (ART-like);
# a winner-take-all picks the best prototype and a leaky layer smooths it.
schema_version: 1
network: demo
doc: Online clustering by one-shot recruitment under a vigilance threshold
params:
  vigilance: 0.85
  dims: 8
groups:
  points:  {type: basic.clusters, size: "${dims}", params: {clusters: 6, sigma: 0.02}}
  protos:  {type: basic.prototypes, size: 64, params: {vigilance: "${vigilance}"}}
  winner:  {type: basic.wta, params: {threshold: 0.0}}
  trace:   {type: basic.leaky, params: {tau: 5.0}}
links:
  - {from: points, to: protos, type: one_to_all, weights: zeros, learning: one_shot}
  - {from: protos, to: winner}
  - {from: winner, to: trace, type: one_to_one}
record: [points.label, protos, protos.recruited, winner.winner, trace]
