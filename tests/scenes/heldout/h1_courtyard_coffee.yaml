# Held-out: an outdoor courtyard in bright light; 3 coffee-cup photos (one far and small, one yawed
# 30 deg near a view's edge) among a food photo, a toy photo, a coffee-brown plate and saturated plates.
# Views 90 and 270 hold no target.
name: heldout-courtyard-coffee
room:
  panorama: ../../data/blender_courtyard.exr
sample: ../../data/coffee.png
targets:
  - {image: ../../data/coffee.png, width_m: 0.45, azimuth_deg: 20, elevation_deg: -8, distance_m: 2.8}
  - {image: ../../data/coffee.png, width_m: 0.4, azimuth_deg: 150, elevation_deg: 5, distance_m: 4.8}
  - {image: ../../data/coffee.png, width_m: 0.5, azimuth_deg: 215, elevation_deg: 0, distance_m: 3.2, yaw_deg: 30}
distractors:
  - {image: ../../data/fruits.jpg, width_m: 0.5, azimuth_deg: -15, elevation_deg: 2, distance_m: 3.0}
  - {color: [0, 140, 255], width_m: 0.4, height_m: 0.4, azimuth_deg: 60, elevation_deg: -5, distance_m: 2.7}
  - {image: ../../data/stuff.jpg, width_m: 0.55, azimuth_deg: 100, elevation_deg: 4, distance_m: 2.9}
  - {color: [30, 30, 230], width_m: 0.4, height_m: 0.35, azimuth_deg: 170, elevation_deg: -12, distance_m: 2.6}
  - {color: [40, 70, 110], width_m: 0.45, height_m: 0.3, azimuth_deg: 250, elevation_deg: 0, distance_m: 3.0}
  - {image: ../../data/rubberwhale1.png, width_m: 0.55, azimuth_deg: 300, elevation_deg: -6, distance_m: 2.8}
views: [0, 90, 180, 270]
lighting: [{gain: 1.2, offset: 0}, {gain: 1.1, offset: 5}, {gain: 1.0, offset: 0}, {gain: 0.9, offset: 0}]
noise_sigma: 2.5
seed: 21
