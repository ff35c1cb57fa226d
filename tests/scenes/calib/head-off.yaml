# The default apartment (config/scenes/default.yaml: its four targets and distractors) with eight
# 5x4 chessboards (tests/data/calibration/board5x4.png, squares of 4 cm) in front of the first
# view, and a head whose telephoto and PTU sit off the defaults that saccaded assumes without a
# calibration. saccade-calib head must recover the head: block below (tests/unit/calib,
# SaccadeCalib.Head*; docs/calibration.md, "Head calibration").
name: head-calibration
room:
  panorama: ../../data/blender_interior.exr
sample: ../../data/box.png
targets:
  - {image: ../../data/box.png, width_m: 0.45, azimuth_deg: 8, elevation_deg: 3, distance_m: 3.0}
  - {image: ../../data/box.png, width_m: 0.45, azimuth_deg: 96, elevation_deg: -6, distance_m: 3.2, yaw_deg: 10}
  - {image: ../../data/box.png, width_m: 0.45, azimuth_deg: 183, elevation_deg: 7, distance_m: 2.8}
  - {image: ../../data/box.png, width_m: 0.45, azimuth_deg: 262, elevation_deg: 0, distance_m: 3.0, yaw_deg: -15}
distractors:
  - {color: [30, 30, 230], width_m: 0.45, height_m: 0.45, azimuth_deg: -24, elevation_deg: -10, distance_m: 2.5}
  - {color: [0, 220, 255], width_m: 0.35, height_m: 0.5, azimuth_deg: 30, elevation_deg: 12, distance_m: 2.8}
  - {image: ../../data/fruits.jpg, width_m: 0.6, azimuth_deg: 122, elevation_deg: 6, distance_m: 3.0}
  - {color: [230, 60, 20], width_m: 0.4, height_m: 0.4, azimuth_deg: 68, elevation_deg: -9, distance_m: 2.6}
  - {image: ../../data/graf1.png, width_m: 0.7, azimuth_deg: 158, elevation_deg: -4, distance_m: 3.2}
  - {color: [220, 40, 220], width_m: 0.4, height_m: 0.3, azimuth_deg: 214, elevation_deg: 15, distance_m: 2.7}
  - {image: ../../data/green_sign.jpg, width_m: 0.5, azimuth_deg: 238, elevation_deg: -8, distance_m: 3.0}
  - {image: ../../data/coffee.png, width_m: 0.5, azimuth_deg: 298, elevation_deg: -10, distance_m: 2.4}
  - {color: [240, 240, 40], width_m: 0.4, height_m: 0.4, azimuth_deg: 328, elevation_deg: 8, distance_m: 2.9}
  # The boards: 8 x 7 squares of 4 cm (inner corners 5 x 4, one square of white margin).
  - {image: ../../data/calibration/board5x4.png, width_m: 0.32, azimuth_deg: -38, elevation_deg: -5, distance_m: 1.6, yaw_deg: 15}
  - {image: ../../data/calibration/board5x4.png, width_m: 0.32, azimuth_deg: -12, elevation_deg: 17, distance_m: 2.6, yaw_deg: -12}
  - {image: ../../data/calibration/board5x4.png, width_m: 0.32, azimuth_deg: 18, elevation_deg: -8, distance_m: 1.6, yaw_deg: 20}
  - {image: ../../data/calibration/board5x4.png, width_m: 0.32, azimuth_deg: 38, elevation_deg: -1, distance_m: 2.6, yaw_deg: -20}
  - {image: ../../data/calibration/board5x4.png, width_m: 0.32, azimuth_deg: -6, elevation_deg: -19, distance_m: 1.7, yaw_deg: 5}
  - {image: ../../data/calibration/board5x4.png, width_m: 0.32, azimuth_deg: 16, elevation_deg: 22, distance_m: 2.5, yaw_deg: 10}
  - {image: ../../data/calibration/board5x4.png, width_m: 0.32, azimuth_deg: -26, elevation_deg: 24, distance_m: 1.7, yaw_deg: -15}
  - {image: ../../data/calibration/board5x4.png, width_m: 0.32, azimuth_deg: 36, elevation_deg: -22, distance_m: 2.5, yaw_deg: 0}
views: [0, 90, 180, 270]
lighting: [{gain: 1.0, offset: 0}, {gain: 0.85, offset: 10}, {gain: 1.1, offset: -5}, {gain: 0.95, offset: 0}]
noise_sigma: 2.0
seed: 1
# The true head (saccaded's defaults: telephoto 12 deg, offset [0, -0.04, 0.05], PTU origin
# [0, -0.10, 0], no rotations, zero [0, 0]).
head:
  telephoto: {hfov_deg: 12.3, offset_m: [0.008, -0.052, 0.061], rotation_deg: [0, 0.8, -0.3]}
  ptu: {origin_m: [0.012, -0.115, 0.018], rotation_deg: [0.6, 0, -0.4], zero_deg: [1.5, -2.0]}
