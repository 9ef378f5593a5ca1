# Bag-of-words place cells (../shared/papers/001_396ed065013e9bba.txt, Fig. 2,
# section V-A): the robot's 360° view, north-referenced (io.panorama with
# frame: world, column 0 looks at azimuth 0: the compass plays the paper's
# artificial north landmark), is taken as 12 overlapping perspective snapshots
# (NAO's 61° field, one every 30°); the SIFT bag-of-words landmarks of each
# snapshot (words over a k-means vocabulary, ten k-means spatial clusters per
# image) are kept only within the central 60 % of the image, their x referred
# to the north (place.bow_landmarks); each landmark is recognised or learned by
# the what group (eq. 2, vigilance, eq. 1; strict competition: only the
# detected landmark), its azimuth encoded by the where group (eqs. 3-4, the
# closest preferred direction at 1 and a lateral diffusion of σ px); the
# merging matrix holds the what x where constellation of the panorama and EC-DG
# place cells learn it (one-shot, on `learn`) and recognise it (mean over the
# learned entries).
#
# Variants: bow_places_soft.yaml (soft competition in the what group, as LPMP's
# Pr), bow_places_soft_rho.yaml (the same, place cells averaging the best half
# of their learned entries, ρ_L = 0.5) and bow_places_diffusion.yaml (a wider
# lateral diffusion in the where group), against the paper's stated weakness
# (recognition falls when the robot is displaced slightly from a learned place).
#
# The vocabulary: `vocabulary` (.npy) if it exists, else built from the images
# of `templates` and saved there (scripts/bow_places.py renders grid9 snapshots
# from random poses as templates). Places, and the landmarks not recognised in
# their panorama, are learned at `learn_steps` (the same learn signal gates the
# what group's recruitment: between learning steps the landmarks are only
# recognised, with their eq. (2) activity even below the vigilance), or on the
# novelty of the previous step when `place_vigilance` > 0 and the ec.novel ->
# learn link is used (scripts/bow_places.py test #3 adds it).
network: bow_places
doc: Bag-of-words place cells (12 SIFT snapshots, what/where, merging matrix, EC-DG) in grid9
params:
  world: grid9
  width: 1440           # panorama px over 360° (X_total), 4 px/deg
  height: 240           # 60° of elevation
  snapshots: 12         # section V-A: twelve overlapping images per panorama
  fov: 60.97            # NAO camera, horizontal field (deg)
  image_size: [240, 180]
  centre: 0.6           # section V-A: landmarks within the central 60 % of each image
  n_words: 100          # Fig. 3b: histograms of size 100
  n_landmarks: 10       # section V-A: ten landmarks per image
  vocabulary: results/bow_places/vocabulary.npy
  # default vocabulary images: real KITTI frames from the shared data (SIFT words
  # are generic); scripts/bow_places.py passes grid9 snapshots instead
  templates: kitti_excerpts/*/image_l/00000*.png
  what_vigilance: 0.9   # landmark recognition threshold (calibrated, not in the paper)
  competition: wta      # the paper: only the detected landmark enters the matrix
  interpretations: 4    # soft competition: W (LPMP Tab. 1 "Nb. Int.")
  what_threshold: 0.0   # a_j at or below this never enters the matrix
  where_size: 36        # dim: preferred directions every 10°
  where_sigma: 40.0     # px: one spacing (X_total / dim)
  where_profile: winner
  rho_l: 1.0
  place_vigilance: 0.0
  learn_steps: [0]
  landmarks: 2048       # capacities
  places: 64
groups:
  robot:  {type: io.robot, params: {world: "${world}", trajectory: places}}
  camera: {type: io.panorama, params: {world: "${world}", width: "${width}", height: "${height}", frame: world}}
  bow:
    type: place.bow_landmarks
    params: {n_words: "${n_words}", n_landmarks: "${n_landmarks}", vocabulary_file: "${vocabulary}",
             templates: "${templates}", snapshots: "${snapshots}", fov: "${fov}",
             image_size: "${image_size}", centre: "${centre}"}
  what:
    type: place.bow_what
    size: "${landmarks}"
    params: {vigilance: "${what_vigilance}", competition: "${competition}",
             interpretations: "${interpretations}", threshold: "${what_threshold}"}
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
