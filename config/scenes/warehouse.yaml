# A warehouse (HDR panorama) with two graffiti posters to find, each shown from a different
# angle, among posters of other kinds and two colour plates.
name: warehouse
room:
  panorama: ../../tests/data/pmndrs_warehouse.exr
sample: ../../tests/data/graf1.png
targets:
  - {image: ../../tests/data/graf1.png, width_m: 0.7, azimuth_deg: 60, elevation_deg: 2, distance_m: 3.4, yaw_deg: 25}
  - {image: ../../tests/data/graf1.png, width_m: 0.7, azimuth_deg: 235, elevation_deg: -2, distance_m: 3.0, yaw_deg: -20}
distractors:
  - {image: ../../tests/data/box.png, width_m: 0.45, azimuth_deg: 10, elevation_deg: -5, distance_m: 2.8}
  - {image: ../../tests/data/home.jpg, width_m: 0.6, azimuth_deg: 110, elevation_deg: 8, distance_m: 3.1}
  - {color: [20, 20, 240], width_m: 0.4, height_m: 0.4, azimuth_deg: 160, elevation_deg: -8, distance_m: 2.6}
  - {image: ../../tests/data/building.jpg, width_m: 0.6, azimuth_deg: 195, elevation_deg: 5, distance_m: 3.0}
  - {color: [0, 230, 255], width_m: 0.4, height_m: 0.4, azimuth_deg: 300, elevation_deg: 10, distance_m: 2.7}
views: [0, 90, 180, 270]
noise_sigma: 2.0
seed: 11
