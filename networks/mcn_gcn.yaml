# Minicolumn network with predictive sensory input connections (PSICs) from a
# grid-cell network (GCN) driven by odometry, ../shared/papers/003_f315cfbc06222fac.txt
# section V and Fig. 1 (bottom): the PLCs are removed; the GCN is moved by the
# odometry, its binary code (top t_GCN = 10 % of the active cells) predicts
# minicolumn cells (eq. 1), bursting winners learn PSICs (eq. 2), and the
# active cells inject energy back into the GCN (eq. 3, s = 1e-4, cooldown 5),
# read one step later (delay 1).
# The paper's GCN is 100×100×18 cells of 0.5 m × 0.5 m × 20° for a robot;
# the Nordland train covers up to ~350 m between frames, so cell_size is a
# network parameter (20 m here; 0.5 m for the indoor corridor).
network: mcn_gcn
doc: Minicolumn network with PSICs from a grid-cell network driven by Nordland GPS odometry
include: mcn.yaml
params:
  prediction: sensory
  cell: 20.0
  top_percent: 10.0
groups:
  frames: {params: {gps: true}}          # the GCN is moved by the GPS odometry (frames.delta)
  gcn: {type: entorhinal.grid_cells, size: [100, 100, 18],
        params: {cell_size: ["${cell}", "${cell}"], sigma_inh: [7.0, 7.0, 2.5], cutoff: 0.001,
                 top_percent: "${top_percent}", start: [50.0, 50.0, 0.0]}}
  mcn: {params: {energy_scale: 1.0e-4, cooldown: 5}}
links:
  - {from: frames.delta, to: gcn, role: motion}
  - {from: gcn.code, to: mcn, role: gcn}
  - {from: mcn.energy, to: gcn, role: energy, delay: 1}
record: [gcn.pose, gcn.n_active]
