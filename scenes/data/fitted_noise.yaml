# Range noise and dropouts fitted to real scans (realdata.noisefit). Recompute with
#   slamfd fit-noise LOG [LOG ...] --out fitted_noise.yaml
# from the logs:
#   acapulco-corrected.log.gz
#   aces-corrected.log.gz
#   belgioioso-corrected.log.gz
#   edmonton-corrected.log.gz
#   fhw-corrected.log.gz
#   freiburg-101-corrected.log.gz
#   intel-corrected.log.gz
#   orebro-corrected.log.gz
#   seattle-corrected.log.gz
# The random indoor world draws its sensor noise and dropouts within `ranges` (scenes.profiles).
logs:
  acapulco-corrected.log.gz:
    range_noise: 0.036114
    quantization: 0.01
    dropout: 4.6e-05
    mixed_pixel_rate: 0.42635
    max_incidence: 74.377848
    scans: 861
    samples: 39574
    beams: 43583
    edges: 17237
  aces-corrected.log.gz:
    range_noise: 0.025293
    quantization: 0.01
    dropout: 0.0
    mixed_pixel_rate: 0.55621
    max_incidence: 76.110443
    scans: 440
    samples: 41120
    beams: 50210
    edges: 6111
  belgioioso-corrected.log.gz:
    range_noise: 0.007327
    quantization: 0.01
    dropout: 2.0e-05
    mixed_pixel_rate: 0.203667
    max_incidence: 77.323452
    scans: 395
    samples: 91445
    beams: 98393
    edges: 5018
  edmonton-corrected.log.gz:
    range_noise: 0.039303
    quantization: 0.01
    dropout: 9.7e-05
    mixed_pixel_rate: 0.419895
    max_incidence: 72.519965
    scans: 340
    samples: 19142
    beams: 20639
    edges: 5911
  fhw-corrected.log.gz:
    range_noise: 0.025057
    quantization: 0.01
    dropout: 0.0
    mixed_pixel_rate: 0.395471
    max_incidence: 75.659777
    scans: 488
    samples: 42695
    beams: 48230
    edges: 9715
  freiburg-101-corrected.log.gz:
    range_noise: 0.006155
    quantization: 0.01
    dropout: 0.000193
    mixed_pixel_rate: 0.297306
    max_incidence: 75.910197
    scans: 292
    samples: 47569
    beams: 51748
    edges: 6236
  intel-corrected.log.gz:
    range_noise: 0.004691
    quantization: 0.01
    dropout: 9.7e-05
    mixed_pixel_rate: 0.364721
    max_incidence: 75.775413
    scans: 910
    samples: 81452
    beams: 93086
    edges: 11905
  orebro-corrected.log.gz:
    range_noise: 0.004417
    quantization: 0.001
    dropout: 0.000112
    mixed_pixel_rate: 0.414771
    max_incidence: 72.943925
    scans: 237
    samples: 16688
    beams: 17863
    edges: 3561
  seattle-corrected.log.gz:
    range_noise: 0.003925
    quantization: 0.01
    dropout: 0.000524
    mixed_pixel_rate: 0.492926
    max_incidence: 79.151874
    scans: 241
    samples: 57187
    beams: 66748
    edges: 2686
ranges:
  range_noise:
  - 0.0039
  - 0.0393
  dropout:
  - 0.0
  - 0.0005
