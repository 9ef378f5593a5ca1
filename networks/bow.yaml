# Bag-of-words place cells (../shared/papers/001_396ed065013e9bba.txt, Fig. 2):
# the robot's 360° panorama, north-referenced (frame: world, column 0 looks at
# azimuth 0: the compass plays the paper's artificial north landmark), is cut
# into SIFT bag-of-words landmarks (vision.sift_bow: word histograms over a
# k-means vocabulary, k-means spatial clusters of key-points); each landmark is
# recognised or learned by the what group (eq. 2, vigilance, eq. 1), its x in
# the panorama encoded by the where group (eqs. 3-4); the merging matrix holds
# the what x where constellation of the panorama and EC-DG place cells learn it
# (one-shot, on `learn`) and recognise it (mean over the learned entries).
#
# Why the whole panorama rather than 12 perspective snapshots: io.panorama
# already gives the stitched, north-aligned 360° view; the 12 overlapping images
# and the "central 60 %" filter of the paper only serve to see each landmark
# once and to refer its x to the north mark, which the panorama does directly
# (landmark x = azimuth from north in px). bow_merge's `reset` input allows the
# 12-snapshot variant if wanted.
#
# The vocabulary: `vocabulary` (.npy) if it exists, else built from the images
# of `templates` and saved there (scripts/bow_tests.py renders grid9 panoramas
# from random poses as templates). Places, and the landmarks not recognised
# in their panorama, are learned at `learn_steps` (the same learn signal gates
# the what group's recruitment: between learning steps the landmarks are only
# recognised, with their eq. (2) activity even below the vigilance), or on
# the novelty of the previous step when `place_vigilance` > 0 and the
# ec.novel -> learn link is used (scripts/bow_tests.py test #3 adds it).
network: bow
doc: Bag-of-words place cells (SIFT landmarks, what/where, merging matrix, EC-DG) in grid9
params:
  world: grid9
  width: 1080           # panorama px over 360° (X_total)
  height: 180
  n_words: 100          # Fig. 3b: histograms of size 100
  n_landmarks: 12       # spatial clusters per panorama (9 objects in grid9)
  vocabulary: results/bow/vocabulary.npy
  # default vocabulary images: real KITTI frames from the shared data (SIFT words
  # are generic); scripts/bow_tests.py passes grid9 renders instead
  templates: kitti_excerpts/*/image_l/00000*.png
  what_vigilance: 0.9   # landmark recognition threshold (calibrated, not in the paper)
  where_size: 36        # dim: preferred directions every 10°
  where_sigma: 30.0     # px: one spacing
  where_profile: winner
  rho_l: 1.0
  place_vigilance: 0.0
  learn_steps: [0]
  landmarks: 512        # capacities
  places: 64
groups:
  robot:  {type: io.robot, params: {world: "${world}", trajectory: places}}
  camera: {type: io.panorama, params: {world: "${world}", width: "${width}", height: "${height}", frame: world}}
  bow:
    type: vision.sift_bow
    params: {n_words: "${n_words}", n_landmarks: "${n_landmarks}", vocabulary_file: "${vocabulary}",
             templates: "${templates}"}
  what:   {type: place.bow_what, size: "${landmarks}", params: {vigilance: "${what_vigilance}"}}
  where:
    type: place.bow_where
    size: "${where_size}"
    params: {x_total: "${width}", sigma: "${where_sigma}", profile: "${where_profile}"}
  merge:  {type: place.bow_merge}
  learn:  {type: place.learn_signal, params: {steps: "${learn_steps}"}}
  ec:     {type: place.ec_dg, size: "${places}", params: {rho_l: "${rho_l}", vigilance: "${place_vigilance}"}}
links:
  - {from: robot.pose, to: camera, role: pose}
  - {from: robot.time, to: camera, role: time}
  - {from: camera.image, to: bow, role: image}
  - {from: bow.histograms, to: what, role: histograms}
  - {from: bow.count, to: what, role: count}
  - {from: bow.x, to: where, role: x}
  - {from: bow.count, to: where, role: count}
  - {from: what, to: merge, role: what}
  - {from: where, to: merge, role: where}
  - {from: learn, to: ec, role: learn, type: modulation}
  - {from: learn, to: what, role: learn, type: modulation}   # landmarks learned with their place
  - {from: merge, to: ec, role: in, type: one_to_all, weights: zeros,
     learning: {rule: binary_one_shot, threshold: 0.999}}
record: [robot.pose, ec, ec.winner, ec.recruited, what.count]
