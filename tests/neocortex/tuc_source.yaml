# The TUC corridor log alone (tests/neocortex/test_real_data.py).
network: tuc_source
groups:
  log: {type: io.tuc_log, params: {environment: Corridor, range: [1000, 2200]}}
links: []
