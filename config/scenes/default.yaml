# The default simulated room (like the paper's experiment): four copies of one target, the box of
# the OpenCV samples, one per wall at about 3 m, among distractors that are MORE salient
# bottom-up (saturated colour plates, colourful posters) so that bottom-up attention alone is
# drawn to them first. Keys: docs/config.md, "## Simulated world".
name: default-apartment
room:
  panorama: ../../tests/data/blender_interior.exr
sample: ../../tests/data/box.png
targets:
  - {image: ../../tests/data/box.png, width_m: 0.45, azimuth_deg: 8, elevation_deg: 3, distance_m: 3.0}
  - {image: ../../tests/data/box.png, width_m: 0.45, azimuth_deg: 96, elevation_deg: -6, distance_m: 3.2, yaw_deg: 10}
  - {image: ../../tests/data/box.png, width_m: 0.45, azimuth_deg: 183, elevation_deg: 7, distance_m: 2.8}
  - {image: ../../tests/data/box.png, width_m: 0.45, azimuth_deg: 262, elevation_deg: 0, distance_m: 3.0, yaw_deg: -15}
distractors:
  - {color: [30, 30, 230], width_m: 0.45, height_m: 0.45, azimuth_deg: -24, elevation_deg: -10, distance_m: 2.5}
  - {color: [0, 220, 255], width_m: 0.35, height_m: 0.5, azimuth_deg: 30, elevation_deg: 12, distance_m: 2.8}
  - {image: ../../tests/data/fruits.jpg, width_m: 0.6, azimuth_deg: 122, elevation_deg: 6, distance_m: 3.0}
  - {color: [230, 60, 20], width_m: 0.4, height_m: 0.4, azimuth_deg: 68, elevation_deg: -9, distance_m: 2.6}
  - {image: ../../tests/data/graf1.png, width_m: 0.7, azimuth_deg: 158, elevation_deg: -4, distance_m: 3.2}
  - {color: [220, 40, 220], width_m: 0.4, height_m: 0.3, azimuth_deg: 214, elevation_deg: 15, distance_m: 2.7}
  - {image: ../../tests/data/green_sign.jpg, width_m: 0.5, azimuth_deg: 238, elevation_deg: -8, distance_m: 3.0}
  - {image: ../../tests/data/coffee.png, width_m: 0.5, azimuth_deg: 298, elevation_deg: -10, distance_m: 2.4}
  - {color: [240, 240, 40], width_m: 0.4, height_m: 0.4, azimuth_deg: 328, elevation_deg: 8, distance_m: 2.9}
views: [0, 90, 180, 270]
lighting: [{gain: 1.0, offset: 0}, {gain: 0.85, offset: 10}, {gain: 1.1, offset: -5}, {gain: 0.95, offset: 0}]
noise_sigma: 2.0
seed: 1
