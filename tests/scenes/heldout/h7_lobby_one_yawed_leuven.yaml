# Held-out: a lobby, M = 1: one street-facade photo (Leuven) at 4 m yawed -35 deg, in the last,
# dimmer view; another facade photo, a graffiti poster, an aloe photo and saturated plates distract.
name: heldout-lobby-one-yawed-leuven
room:
  panorama: ../../data/pmndrs_lobby.exr
sample: ../../data/leuvenA.jpg
targets:
  - {image: ../../data/leuvenA.jpg, width_m: 0.6, azimuth_deg: 255, elevation_deg: 4, distance_m: 4.0, yaw_deg: -35}
distractors:
  - {color: [30, 30, 230], width_m: 0.4, height_m: 0.4, azimuth_deg: -30, elevation_deg: -6, distance_m: 2.6}
  - {image: ../../data/building.jpg, width_m: 0.6, azimuth_deg: 20, elevation_deg: 2, distance_m: 3.0}
  - {image: ../../data/graf1.png, width_m: 0.7, azimuth_deg: 100, elevation_deg: 0, distance_m: 3.2}
  - {image: ../../data/aloeL.jpg, width_m: 0.5, azimuth_deg: 160, elevation_deg: -4, distance_m: 2.8}
  - {color: [230, 220, 20], width_m: 0.4, height_m: 0.3, azimuth_deg: 200, elevation_deg: 8, distance_m: 2.7}
  - {color: [0, 140, 255], width_m: 0.4, height_m: 0.4, azimuth_deg: 290, elevation_deg: -10, distance_m: 2.6}
views: [0, 90, 180, 270]
lighting: [{gain: 1.0, offset: 0}, {gain: 0.8, offset: 0}, {gain: 0.9, offset: 0}, {gain: 0.75, offset: 0}]
noise_sigma: 2.5
seed: 27
