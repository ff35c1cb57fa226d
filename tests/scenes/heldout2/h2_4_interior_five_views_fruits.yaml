# Held-out set 2 (written before any search ran on it; do not change after its first run).
# Hard: a hotel room seen in 5 views 72 deg apart (the 90-deg wide views overlap by 18 deg); 4
# fruit photos (colour) among MORE saturated plates of the fruit's own hues (orange, lemon yellow,
# kiwi green) and colourful photos (coffee, toys, graffiti, a yellow palace). One target in the
# overlap of views 0 and 72 (must be counted once), one low (-14 deg) yawed -25 deg in view 144
# (gain 0.75), one far (4.5 m) in the dim view 216 (gain 0.5), one in view 288; each view holds
# one target at most, so most views are mostly distractors. Noise 2.5.
name: heldout2-interior-five-views-fruits
room:
  panorama: ../../data/blender_interior.exr
sample: ../../data/fruits.jpg
targets:
  # 320 * 0.55 / 3.6 = 49 px, in the overlap of views 0 (+36) and 72 (-36)
  - {image: ../../data/fruits.jpg, width_m: 0.55, azimuth_deg: 36, elevation_deg: 5, distance_m: 3.6}
  # 320 * 0.40 / 2.7 = 47 px (about 43 px yawed), low
  - {image: ../../data/fruits.jpg, width_m: 0.4, azimuth_deg: 150, elevation_deg: -14, distance_m: 2.7, yaw_deg: -25}
  # 320 * 0.62 / 4.5 = 44 px, far, dim view 216
  - {image: ../../data/fruits.jpg, width_m: 0.62, azimuth_deg: 205, elevation_deg: 9, distance_m: 4.5}
  # 320 * 0.50 / 3.0 = 53 px
  - {image: ../../data/fruits.jpg, width_m: 0.5, azimuth_deg: 300, elevation_deg: -3, distance_m: 3.0}
distractors:
  - {color: [0, 140, 255], width_m: 0.45, height_m: 0.45, azimuth_deg: -12, elevation_deg: -8, distance_m: 2.6}
  - {color: [30, 220, 240], width_m: 0.4, height_m: 0.4, azimuth_deg: 12, elevation_deg: 12, distance_m: 2.7}
  - {image: ../../data/coffee.png, width_m: 0.5, azimuth_deg: 75, elevation_deg: -5, distance_m: 2.7}
  - {color: [40, 200, 60], width_m: 0.4, height_m: 0.35, azimuth_deg: 105, elevation_deg: 8, distance_m: 2.6}
  - {image: ../../data/rubberwhale1.png, width_m: 0.6, azimuth_deg: 128, elevation_deg: 4, distance_m: 2.9}
  - {color: [30, 30, 230], width_m: 0.4, height_m: 0.4, azimuth_deg: 175, elevation_deg: 0, distance_m: 2.6}
  - {image: ../../data/graf1.png, width_m: 0.7, azimuth_deg: 235, elevation_deg: -4, distance_m: 3.1}
  - {color: [20, 120, 250], width_m: 0.35, height_m: 0.45, azimuth_deg: 265, elevation_deg: 10, distance_m: 2.7}
  - {image: ../../data/home.jpg, width_m: 0.55, azimuth_deg: 330, elevation_deg: 6, distance_m: 2.8}
views: [0, 72, 144, 216, 288]
lighting: [{gain: 1.0, offset: 0}, {gain: 0.9, offset: 0}, {gain: 0.75, offset: 0}, {gain: 0.5, offset: 0}, {gain: 1.1, offset: 0}]
noise_sigma: 2.5
seed: 34
