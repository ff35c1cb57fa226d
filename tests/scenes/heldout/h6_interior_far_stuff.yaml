# Held-out: an interior; 2 desk-clutter photos far away (5.0 m and 4.5 m, 5-6 deg wide in the wide
# image), one yawed 20 deg; nearer coffee, toy and fruit photos and saturated plates distract.
name: heldout-interior-far-stuff
room:
  panorama: ../../data/blender_interior.exr
sample: ../../data/stuff.jpg
targets:
  - {image: ../../data/stuff.jpg, width_m: 0.5, azimuth_deg: 70, elevation_deg: 2, distance_m: 5.0}
  - {image: ../../data/stuff.jpg, width_m: 0.45, azimuth_deg: 200, elevation_deg: -3, distance_m: 4.5, yaw_deg: 20}
distractors:
  - {image: ../../data/coffee.png, width_m: 0.5, azimuth_deg: 10, elevation_deg: 0, distance_m: 2.5}
  - {color: [30, 30, 230], width_m: 0.4, height_m: 0.4, azimuth_deg: 40, elevation_deg: -8, distance_m: 2.6}
  - {image: ../../data/rubberwhale1.png, width_m: 0.55, azimuth_deg: 110, elevation_deg: 3, distance_m: 3.0}
  - {color: [30, 230, 240], width_m: 0.4, height_m: 0.3, azimuth_deg: 160, elevation_deg: 10, distance_m: 2.8}
  - {color: [220, 60, 20], width_m: 0.35, height_m: 0.35, azimuth_deg: 215, elevation_deg: 12, distance_m: 2.7}
  - {image: ../../data/fruits.jpg, width_m: 0.5, azimuth_deg: 250, elevation_deg: -2, distance_m: 2.7}
  - {color: [200, 40, 210], width_m: 0.4, height_m: 0.4, azimuth_deg: 300, elevation_deg: 5, distance_m: 2.9}
views: [0, 90, 180, 270]
noise_sigma: 2.0
seed: 26
