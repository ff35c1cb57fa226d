# Held-out: an apartment with two dim views (gain 0.45 and 0.4); 2 building-facade photos, one
# yawed -20 deg, each in a dim view; another facade photo (Leuven) and an interior photo distract.
name: heldout-apartment-dim-building
room:
  panorama: ../../data/pmndrs_apartment.exr
sample: ../../data/building.jpg
targets:
  - {image: ../../data/building.jpg, width_m: 0.6, azimuth_deg: 95, elevation_deg: 6, distance_m: 3.5, yaw_deg: -20}
  - {image: ../../data/building.jpg, width_m: 0.5, azimuth_deg: 268, elevation_deg: -4, distance_m: 3.0}
distractors:
  - {image: ../../data/leuvenA.jpg, width_m: 0.6, azimuth_deg: 10, elevation_deg: 0, distance_m: 3.0}
  - {color: [40, 230, 240], width_m: 0.4, height_m: 0.4, azimuth_deg: 60, elevation_deg: -8, distance_m: 2.6}
  - {image: ../../data/aloeL.jpg, width_m: 0.45, azimuth_deg: 120, elevation_deg: -3, distance_m: 2.8}
  - {image: ../../data/home.jpg, width_m: 0.55, azimuth_deg: 180, elevation_deg: 3, distance_m: 2.8}
  - {color: [200, 40, 210], width_m: 0.35, height_m: 0.35, azimuth_deg: 230, elevation_deg: 10, distance_m: 2.7}
  - {color: [220, 60, 20], width_m: 0.4, height_m: 0.3, azimuth_deg: 300, elevation_deg: 10, distance_m: 2.9}
views: [0, 90, 180, 270]
lighting: [{gain: 1.0, offset: 0}, {gain: 0.45, offset: 0}, {gain: 0.8, offset: 0}, {gain: 0.4, offset: 8}]
noise_sigma: 3.0
seed: 22
