# Minicolumn network (MCN) with predictive lateral connections (PLCs),
# ../shared/papers/003_f315cfbc06222fac.txt section III and Fig. 1 (top):
# Nordland frames → downsampled, patch-normalised image → sLSBH code → MCN.
# The MCN's winner cells are the place descriptor; scripts/mcn_nordland.py
# compares them with the overlap score (summer as database, winter as query).
# The paper binarises NetVLAD with sLSBH; there is no CNN here, so the
# descriptor is the downsampled image (m = 4096: 8,192 bits, 2,048 set).
network: mcn
doc: Minicolumn network with predictive lateral connections on Nordland frames
params:
  season: summer
  m: 4096
  prediction: lateral
groups:
  frames:   {type: io.nordland, params: {season: "${season}", gps: false}}   # reads no odometry
  template: {type: vision.template, params: {size: [32, 16], patch_normalise: 2}}
  code:     {type: vision.slsbh, params: {m: "${m}", fraction: 0.25}}
  mcn:      {type: neocortex.minicolumns,
             params: {k_max: 100, k_min: 50, connections: 800, cells: 32, theta: 0.55,
                      prediction: "${prediction}"}}
links:
  - {from: frames.image, to: template}
  - {from: template, to: code}
  - {from: code, to: mcn, role: in}
record: [mcn.winners, mcn.n_winners, mcn.stats]
