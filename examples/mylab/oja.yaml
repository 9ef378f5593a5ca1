# Uses the lab's type next to the standard library's.
network: oja_demo
groups:
  x: {type: basic.noise, size: 5, params: {distribution: normal}}
  pca: {type: mylab.oja, params: {eta: 0.005}}
links:
  - {from: x, to: pca}
record: [pca.w]
