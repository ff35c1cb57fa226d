# Held-out set 2 (written before any search ran on it; do not change after its first run).
# Hard: a hall of white curtains and chandeliers (busy black-and-white texture); 3 photos of a
# calibration checkerboard in an office (MRPT), a repetitive pattern that defeats naive feature
# matching, among colourful photos, saturated plates and a grey product label. One target 38 deg
# left of the view-0 centre (near its left edge) yawed 20 deg; two in the dim view 180 (gain
# 0.45): one far (4.4 m) yawed -30 deg, one high (13 deg) at 2.6 m. Views 90 and 270 hold no
# target. Noise 3.5.
name: heldout2-hall-dim-checkerboard
room:
  panorama: ../../data/pmndrs_hall.exr
sample: ../../data/mrpt_office_0_left.jpg
targets:
  # 320 * 0.45 / 3.0 = 48 px (about 45 px yawed), 38 deg left of the view-0 centre
  - {image: ../../data/mrpt_office_0_left.jpg, width_m: 0.45, azimuth_deg: -38, elevation_deg: 8, distance_m: 3.0, yaw_deg: 20}
  # 320 * 0.75 / 4.4 = 55 px (about 47 px yawed), far, dim view 180
  - {image: ../../data/mrpt_office_0_left.jpg, width_m: 0.75, azimuth_deg: 168, elevation_deg: -5, distance_m: 4.4, yaw_deg: -30}
  # 320 * 0.40 / 2.6 = 49 px, high, dim view 180
  - {image: ../../data/mrpt_office_0_left.jpg, width_m: 0.4, azimuth_deg: 194, elevation_deg: 13, distance_m: 2.6}
distractors:
  - {image: ../../data/graf1.png, width_m: 0.7, azimuth_deg: 15, elevation_deg: 0, distance_m: 3.2}
  - {color: [30, 30, 230], width_m: 0.4, height_m: 0.4, azimuth_deg: -10, elevation_deg: -12, distance_m: 2.6}
  - {image: ../../data/scenetext01.jpg, width_m: 0.6, azimuth_deg: 60, elevation_deg: 5, distance_m: 3.0}
  - {color: [30, 220, 240], width_m: 0.4, height_m: 0.3, azimuth_deg: 100, elevation_deg: -8, distance_m: 2.7}
  - {image: ../../data/home.jpg, width_m: 0.55, azimuth_deg: 125, elevation_deg: 8, distance_m: 2.9}
  - {image: ../../data/box.png, grey: true, width_m: 0.5, azimuth_deg: 148, elevation_deg: 2, distance_m: 3.0}
  - {color: [220, 40, 220], width_m: 0.4, height_m: 0.4, azimuth_deg: 215, elevation_deg: -6, distance_m: 2.6}
  - {image: ../../data/rubberwhale1.png, width_m: 0.55, azimuth_deg: 250, elevation_deg: 0, distance_m: 2.9}
  - {image: ../../data/hotel_sign.jpg, width_m: 0.55, azimuth_deg: 295, elevation_deg: -4, distance_m: 2.8}
  - {color: [0, 150, 255], width_m: 0.4, height_m: 0.4, azimuth_deg: -20, elevation_deg: 14, distance_m: 2.7}
views: [0, 90, 180, 270]
lighting: [{gain: 1.05, offset: 0}, {gain: 0.85, offset: 0}, {gain: 0.45, offset: 5}, {gain: 1.2, offset: 0}]
noise_sigma: 3.5
seed: 35
