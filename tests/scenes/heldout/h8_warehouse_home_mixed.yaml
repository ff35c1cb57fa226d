# Held-out: a warehouse; 4 living-room photos mixing the cases: one 5 deg inside the left edge of
# view 0, one high (10 deg) yawed 25 deg, two in the dim view 180 (one near at 2.4 m, one far at
# 4.5 m); a grey photo of posters, a facade, the OpenCV box and saturated plates distract.
name: heldout-warehouse-home-mixed
room:
  panorama: ../../data/pmndrs_warehouse.exr
sample: ../../data/home.jpg
targets:
  - {image: ../../data/home.jpg, width_m: 0.5, azimuth_deg: -40, elevation_deg: 0, distance_m: 3.0}
  - {image: ../../data/home.jpg, width_m: 0.55, azimuth_deg: 80, elevation_deg: 10, distance_m: 3.6, yaw_deg: 25}
  - {image: ../../data/home.jpg, width_m: 0.4, azimuth_deg: 172, elevation_deg: -8, distance_m: 2.4}
  - {image: ../../data/home.jpg, width_m: 0.5, azimuth_deg: 190, elevation_deg: 5, distance_m: 4.5}
distractors:
  - {image: ../../data/tracking_box1.png, width_m: 0.5, azimuth_deg: 20, elevation_deg: 0, distance_m: 3.0}
  - {color: [30, 30, 230], width_m: 0.4, height_m: 0.4, azimuth_deg: 50, elevation_deg: -12, distance_m: 2.6}
  - {image: ../../data/building.jpg, width_m: 0.6, azimuth_deg: 120, elevation_deg: 2, distance_m: 3.0}
  - {color: [30, 230, 240], width_m: 0.35, height_m: 0.35, azimuth_deg: 150, elevation_deg: 15, distance_m: 2.8}
  - {image: ../../data/box.png, width_m: 0.45, azimuth_deg: 230, elevation_deg: -3, distance_m: 2.8}
  - {color: [40, 200, 40], width_m: 0.4, height_m: 0.3, azimuth_deg: 260, elevation_deg: 6, distance_m: 2.7}
  - {image: ../../data/coffee.png, width_m: 0.45, azimuth_deg: 300, elevation_deg: 0, distance_m: 2.8}
  - {color: [220, 60, 20], width_m: 0.4, height_m: 0.4, azimuth_deg: 330, elevation_deg: 8, distance_m: 2.7}
views: [0, 90, 180, 270]
lighting: [{gain: 1.1, offset: 0}, {gain: 1.0, offset: 0}, {gain: 0.6, offset: 0}, {gain: 0.9, offset: 0}]
noise_sigma: 3.0
seed: 28
