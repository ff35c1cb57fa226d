# Held-out: a hall; 3 photos of toys (Middlebury RubberWhale): one straddling the border of views 0
# and 90, one 38 deg off the centre of view 90 (near its edge), one high up (22 deg) near the top
# edge; fruit, desk-clutter and coffee photos and saturated plates distract; view 180 dimmer.
name: heldout-hall-edges-rubberwhale
room:
  panorama: ../../data/pmndrs_hall.exr
sample: ../../data/rubberwhale1.png
targets:
  - {image: ../../data/rubberwhale1.png, width_m: 0.55, azimuth_deg: 45, elevation_deg: 0, distance_m: 3.0}
  - {image: ../../data/rubberwhale1.png, width_m: 0.5, azimuth_deg: 128, elevation_deg: 2, distance_m: 3.2}
  - {image: ../../data/rubberwhale1.png, width_m: 0.5, azimuth_deg: 265, elevation_deg: 22, distance_m: 2.8}
distractors:
  - {image: ../../data/fruits.jpg, width_m: 0.5, azimuth_deg: 10, elevation_deg: 0, distance_m: 3.0}
  - {color: [40, 200, 40], width_m: 0.4, height_m: 0.4, azimuth_deg: 80, elevation_deg: -12, distance_m: 2.6}
  - {image: ../../data/stuff.jpg, width_m: 0.55, azimuth_deg: 170, elevation_deg: -5, distance_m: 2.9}
  - {color: [30, 220, 240], width_m: 0.4, height_m: 0.3, azimuth_deg: 200, elevation_deg: 18, distance_m: 2.7}
  - {image: ../../data/coffee.png, width_m: 0.45, azimuth_deg: 220, elevation_deg: -4, distance_m: 2.8}
  - {color: [30, 30, 230], width_m: 0.45, height_m: 0.45, azimuth_deg: 300, elevation_deg: 0, distance_m: 2.7}
  - {color: [220, 80, 20], width_m: 0.35, height_m: 0.35, azimuth_deg: 340, elevation_deg: 15, distance_m: 2.8}
views: [0, 90, 180, 270]
lighting: [{gain: 1.0, offset: 0}, {gain: 1.0, offset: 0}, {gain: 0.7, offset: 0}, {gain: 1.0, offset: 0}]
noise_sigma: 2.0
seed: 24
