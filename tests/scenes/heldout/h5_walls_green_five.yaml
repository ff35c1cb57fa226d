# Held-out: a box room of four photographed walls (living room, facade, aloe, graffiti); 5 green
# word signs: two in view 0, one yawed -30 deg, one small (0.35 m) at 3.4 m, one near the right edge
# of view 270; a HOTEL sign, a street-sign photo and two green colour plates (the target's colour)
# distract; views 180 and 270 dimmer.
name: heldout-walls-green-five
room:
  walls:
    front: ../../data/home.jpg
    right: ../../data/building.jpg
    back: ../../data/aloeL.jpg
    left: ../../data/graf3.png
  size_m: [7.0, 8.0, 3.0]
  camera_height_m: 1.4
  floor_color: [90, 100, 120]
  ceiling_color: [220, 225, 230]
sample: ../../data/green_sign.jpg
targets:
  - {image: ../../data/green_sign.jpg, width_m: 0.45, azimuth_deg: -10, elevation_deg: 3, distance_m: 3.2}
  - {image: ../../data/green_sign.jpg, width_m: 0.4, azimuth_deg: 12, elevation_deg: -6, distance_m: 3.0}
  - {image: ../../data/green_sign.jpg, width_m: 0.5, azimuth_deg: 100, elevation_deg: 8, distance_m: 2.8, yaw_deg: -30}
  - {image: ../../data/green_sign.jpg, width_m: 0.35, azimuth_deg: 190, elevation_deg: 0, distance_m: 3.4}
  - {image: ../../data/green_sign.jpg, width_m: 0.5, azimuth_deg: 310, elevation_deg: -3, distance_m: 2.6}
distractors:
  - {image: ../../data/hotel_sign.jpg, width_m: 0.5, azimuth_deg: 35, elevation_deg: 0, distance_m: 3.0}
  - {color: [60, 170, 40], width_m: 0.45, height_m: 0.35, azimuth_deg: 80, elevation_deg: -10, distance_m: 2.8}
  - {image: ../../data/scenetext01.jpg, width_m: 0.55, azimuth_deg: 150, elevation_deg: 2, distance_m: 2.8}
  - {color: [50, 190, 60], width_m: 0.5, height_m: 0.4, azimuth_deg: 230, elevation_deg: 4, distance_m: 2.9}
  - {color: [30, 30, 230], width_m: 0.4, height_m: 0.4, azimuth_deg: 260, elevation_deg: 12, distance_m: 2.7}
views: [0, 90, 180, 270]
lighting: [{gain: 1.0, offset: 0}, {gain: 0.85, offset: 0}, {gain: 0.7, offset: 0}, {gain: 0.75, offset: 5}]
noise_sigma: 2.5
seed: 25
