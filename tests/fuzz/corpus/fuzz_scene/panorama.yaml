name: fuzz-room
room:
  panorama: pano.png
sample: sample.png
targets:
  - {image: plate.png, width_m: 0.45, azimuth_deg: 8, elevation_deg: 3, distance_m: 3.0}
  - {image: plate.png, width_m: 0.45, height_m: 0.3, azimuth_deg: 96, elevation_deg: -6, distance_m: 3.2, yaw_deg: 10}
distractors:
  - {color: [30, 30, 230], width_m: 0.45, height_m: 0.45, azimuth_deg: -24, elevation_deg: -10, distance_m: 2.5}
views: [0, 90, 180, 270]
lighting: [{gain: 1.0, offset: 0}, {gain: 0.85, offset: 10}, {gain: 1.1, offset: -5}, {gain: 0.95, offset: 0}]
noise_sigma: 2.0
seed: 1
