# A small room for the daemon's end-to-end test: two green signs, one per view, at 3 m, and two
# dimmer distractors. The whole search takes a few seconds at the test's time scale.
name: two-signs
room:
  panorama: ../../data/pmndrs_apartment.exr
sample: ../../data/green_sign.jpg
targets:
  - {image: ../../data/green_sign.jpg, width_m: 0.6, azimuth_deg: 5, elevation_deg: 2, distance_m: 3.0}
  - {image: ../../data/green_sign.jpg, width_m: 0.6, azimuth_deg: 176, elevation_deg: -3, distance_m: 3.0}
distractors:
  - {image: ../../data/coffee.png, width_m: 0.5, azimuth_deg: -25, elevation_deg: -8, distance_m: 2.8}
  - {color: [40, 40, 160], width_m: 0.3, height_m: 0.3, azimuth_deg: 200, elevation_deg: 10, distance_m: 3.0}
views: [0, 180]
noise_sigma: 2.0
seed: 3
