# Held-out: a city street, 6 views of 60 deg (overlapping 90-deg wide views); 4 street-sign photos:
# one in the overlap of two views (must count once), two close together in one view, one at 4 m
# yawed 15 deg; other signs (HOTEL, green word sign) and saturated plates distract.
name: heldout-city-six-views-scenetext
room:
  panorama: ../../data/pmndrs_city.exr
sample: ../../data/scenetext01.jpg
targets:
  - {image: ../../data/scenetext01.jpg, width_m: 0.6, azimuth_deg: 30, elevation_deg: 4, distance_m: 3.2}
  - {image: ../../data/scenetext01.jpg, width_m: 0.5, azimuth_deg: 118, elevation_deg: -5, distance_m: 4.0, yaw_deg: 15}
  - {image: ../../data/scenetext01.jpg, width_m: 0.45, azimuth_deg: 200, elevation_deg: 8, distance_m: 2.6}
  - {image: ../../data/scenetext01.jpg, width_m: 0.45, azimuth_deg: 212, elevation_deg: -10, distance_m: 3.0, yaw_deg: -25}
distractors:
  - {color: [30, 30, 230], width_m: 0.4, height_m: 0.4, azimuth_deg: 0, elevation_deg: -15, distance_m: 2.6}
  - {image: ../../data/hotel_sign.jpg, width_m: 0.5, azimuth_deg: 75, elevation_deg: 2, distance_m: 3.0}
  - {color: [230, 230, 20], width_m: 0.35, height_m: 0.35, azimuth_deg: 140, elevation_deg: 12, distance_m: 2.7}
  - {image: ../../data/green_sign.jpg, width_m: 0.5, azimuth_deg: 160, elevation_deg: 0, distance_m: 3.0}
  - {color: [0, 150, 255], width_m: 0.4, height_m: 0.3, azimuth_deg: 235, elevation_deg: 5, distance_m: 2.8}
  - {image: ../../data/building.jpg, width_m: 0.6, azimuth_deg: 260, elevation_deg: 3, distance_m: 3.2}
  - {color: [30, 230, 240], width_m: 0.4, height_m: 0.4, azimuth_deg: 320, elevation_deg: -6, distance_m: 2.7}
views: [0, 60, 120, 180, 240, 300]
lighting: [{gain: 1.0, offset: 0}, {gain: 0.9, offset: 0}, {gain: 1.1, offset: 0}, {gain: 0.8, offset: 5}, {gain: 1.0, offset: 0}, {gain: 0.95, offset: 0}]
noise_sigma: 2.0
seed: 23
