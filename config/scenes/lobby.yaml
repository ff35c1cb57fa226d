# A lobby (HDR panorama): three green signs at different distances and heights, with colourful
# posters and plates as distractors, and dimmer lighting in two of the views.
name: lobby
room:
  panorama: ../../tests/data/pmndrs_lobby.exr
sample: ../../tests/data/green_sign.jpg
targets:
  - {image: ../../tests/data/green_sign.jpg, width_m: 0.55, azimuth_deg: 40, elevation_deg: 10, distance_m: 3.5}
  - {image: ../../tests/data/green_sign.jpg, width_m: 0.55, azimuth_deg: 175, elevation_deg: -3, distance_m: 2.6, yaw_deg: 20}
  - {image: ../../tests/data/green_sign.jpg, width_m: 0.55, azimuth_deg: 300, elevation_deg: 2, distance_m: 4.0}
distractors:
  - {image: ../../tests/data/hotel_sign.jpg, width_m: 0.5, azimuth_deg: -10, elevation_deg: 0, distance_m: 3.0}
  - {image: ../../tests/data/graf3.png, width_m: 0.7, azimuth_deg: 85, elevation_deg: 3, distance_m: 3.3}
  - {color: [40, 40, 220], width_m: 0.4, height_m: 0.4, azimuth_deg: 130, elevation_deg: -10, distance_m: 2.5}
  - {image: ../../tests/data/fruits.jpg, width_m: 0.5, azimuth_deg: 220, elevation_deg: 8, distance_m: 2.8}
  - {color: [20, 230, 230], width_m: 0.45, height_m: 0.3, azimuth_deg: 255, elevation_deg: -6, distance_m: 2.7}
views: [0, 90, 180, 270]
lighting: [{gain: 1.0, offset: 0}, {gain: 0.7, offset: 0}, {gain: 1.0, offset: 0}, {gain: 0.75, offset: 5}]
noise_sigma: 3.0
seed: 3
