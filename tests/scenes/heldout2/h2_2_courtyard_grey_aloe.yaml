# Held-out set 2 (written before any search ran on it; do not change after its first run).
# Hard: a sunny, colourful courtyard; the sample is the aloe photo in GREY and the 3 targets are
# grey prints of it (no green), among colourful photos (graffiti, fruit, toys, coffee), saturated
# plates (one aloe-green), and a grey product label (the OpenCV box) as a grey look-alike. Two
# targets in the dim view 90 (gain 0.45): one far (4.5 m) yawed -20 deg, one low (-12 deg) 38 deg
# off the view centre (near its right edge); one high (10 deg) yawed 15 deg in view 270. Views 0
# and 180 hold no target. Noise 3.5.
name: heldout2-courtyard-grey-aloe
room:
  panorama: ../../data/blender_courtyard.exr
sample: ../../data/aloeL.jpg
sample_grey: true
targets:
  # 320 * 0.70 / 4.5 = 50 px (about 47 px yawed), dim view 90
  - {image: ../../data/aloeL.jpg, grey: true, width_m: 0.7, azimuth_deg: 95, elevation_deg: 3, distance_m: 4.5, yaw_deg: -20}
  # 320 * 0.36 / 2.6 = 44 px nominal, 38 deg off the view-90 centre, dim view 90
  - {image: ../../data/aloeL.jpg, grey: true, width_m: 0.36, azimuth_deg: 128, elevation_deg: -12, distance_m: 2.6}
  # 320 * 0.55 / 3.4 = 52 px (about 50 px yawed)
  - {image: ../../data/aloeL.jpg, grey: true, width_m: 0.55, azimuth_deg: 300, elevation_deg: 10, distance_m: 3.4, yaw_deg: 15}
distractors:
  - {color: [30, 30, 230], width_m: 0.45, height_m: 0.45, azimuth_deg: -15, elevation_deg: -9, distance_m: 2.6}
  - {image: ../../data/graf1.png, width_m: 0.7, azimuth_deg: 10, elevation_deg: 2, distance_m: 3.0}
  - {image: ../../data/fruits.jpg, width_m: 0.5, azimuth_deg: 65, elevation_deg: -5, distance_m: 2.8}
  - {color: [40, 180, 60], width_m: 0.4, height_m: 0.4, azimuth_deg: 110, elevation_deg: 10, distance_m: 2.7}
  - {image: ../../data/rubberwhale1.png, width_m: 0.6, azimuth_deg: 170, elevation_deg: 0, distance_m: 3.0}
  - {color: [30, 220, 240], width_m: 0.4, height_m: 0.3, azimuth_deg: 200, elevation_deg: 12, distance_m: 2.7}
  - {image: ../../data/coffee.png, width_m: 0.5, azimuth_deg: 240, elevation_deg: -6, distance_m: 2.8}
  - {image: ../../data/box.png, grey: true, width_m: 0.45, azimuth_deg: 278, elevation_deg: -8, distance_m: 3.0}
  - {color: [200, 40, 210], width_m: 0.35, height_m: 0.35, azimuth_deg: 330, elevation_deg: 10, distance_m: 2.6}
views: [0, 90, 180, 270]
lighting: [{gain: 1.15, offset: 0}, {gain: 0.45, offset: 0}, {gain: 1.0, offset: 0}, {gain: 0.8, offset: 5}]
noise_sigma: 3.5
seed: 32
