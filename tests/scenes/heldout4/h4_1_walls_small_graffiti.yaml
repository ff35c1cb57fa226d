# Held-out set 4 (written before any search ran on it; do not change after its first run).
# Hard: small COLOUR prints of a busy photo. The sample is the graffiti photo graf3.png, the sample
# of no earlier room (graf1.png, another view of the same wall, is in no part of this room); the 5
# targets are colour prints of it only 37..51 px wide in the wide image, so its fine spray-paint
# detail is lost and what is left is red, grey and black blotches, on four busy photographed walls
# (a street sign with people and cars, red geraniums over a HOTEL sign, toys under a wooden lattice,
# a street of brick houses). Saturated plates (three of them red) and colourful photos are more
# salient and larger; look-alikes of a target's size: a plain plate of graf3's dark red and a print
# of the red-flowered HOTEL sign, both in the empty view 180. Two targets in view 0 (one far at 4.8
# m, 37 px; one low, yawed -25 deg), one high 28 deg right of the view-90 centre, two in the dim
# view 270 (gain 0.5; one high at 12 deg, yawed 20 deg). View 180 holds no target. Noise 3.0, seed
# 4411.
name: heldout4-walls-small-graffiti
room:
  walls:
    front: ../../data/scenetext01.jpg
    right: ../../data/hotel_sign.jpg
    back: ../../data/rubberwhale1.png
    left: ../../data/leuvenA.jpg
  size_m: [8.0, 11.0, 3.4]
  camera_height_m: 1.5
  floor_color: [40, 60, 110]
  ceiling_color: [200, 215, 225]
sample: ../../data/graf3.png
targets:
  # 320 * 0.50 / 4.8 = 33 px nominal (36 px there, 17 deg left of the view-0 centre), far, view 0
  - {image: ../../data/graf3.png, width_m: 0.5, azimuth_deg: -17, elevation_deg: 7, distance_m: 4.8}
  # 320 * 0.35 / 2.8 = 40 px nominal (less, yawed -25 deg), low, view 0
  - {image: ../../data/graf3.png, width_m: 0.35, azimuth_deg: 21, elevation_deg: -9, distance_m: 2.8, yaw_deg: -25}
  # 320 * 0.40 / 3.3 = 39 px nominal (more, 28 deg right of the view-90 centre), high
  - {image: ../../data/graf3.png, width_m: 0.4, azimuth_deg: 118, elevation_deg: 10, distance_m: 3.3}
  # 320 * 0.40 / 3.2 = 40 px, dim view 270
  - {image: ../../data/graf3.png, width_m: 0.4, azimuth_deg: 255, elevation_deg: -4, distance_m: 3.2}
  # 320 * 0.45 / 3.6 = 40 px nominal (more, 22 deg off centre; yawed 20 deg), high, dim view 270
  - {image: ../../data/graf3.png, width_m: 0.45, azimuth_deg: 292, elevation_deg: 12, distance_m: 3.6, yaw_deg: 20}
distractors:
  # view 0
  - {color: [30, 30, 230], width_m: 0.45, height_m: 0.45, azimuth_deg: 2, elevation_deg: -10, distance_m: 2.7}
  - {image: ../../data/home.jpg, width_m: 0.6, azimuth_deg: -35, elevation_deg: -2, distance_m: 3.0}
  - {color: [0, 220, 255], width_m: 0.4, height_m: 0.35, azimuth_deg: 35, elevation_deg: 8, distance_m: 2.6}
  # view 90
  - {image: ../../data/green_sign.jpg, width_m: 0.5, azimuth_deg: 62, elevation_deg: 9, distance_m: 3.0}
  - {image: ../../data/fruits.jpg, width_m: 0.55, azimuth_deg: 75, elevation_deg: -6, distance_m: 2.8}
  - {color: [220, 40, 220], width_m: 0.4, height_m: 0.4, azimuth_deg: 95, elevation_deg: -12, distance_m: 2.6}
  - {color: [20, 20, 240], width_m: 0.35, height_m: 0.35, azimuth_deg: 105, elevation_deg: 6, distance_m: 2.7}
  # view 180 (no target): look-alikes of a target's size, and salient plates and photos
  - {color: [45, 35, 175], width_m: 0.45, height_m: 0.36, azimuth_deg: 172, elevation_deg: 3, distance_m: 3.6}
  - {image: ../../data/hotel_sign.jpg, width_m: 0.45, azimuth_deg: 190, elevation_deg: 11, distance_m: 3.4}
  - {color: [230, 120, 30], width_m: 0.4, height_m: 0.4, azimuth_deg: 155, elevation_deg: 10, distance_m: 2.7}
  - {image: ../../data/coffee.png, width_m: 0.5, azimuth_deg: 200, elevation_deg: -7, distance_m: 2.8}
  - {image: ../../data/mrpt_office_0_left.jpg, width_m: 0.55, azimuth_deg: 145, elevation_deg: -8, distance_m: 3.0}
  # view 270 (dim)
  - {color: [0, 90, 255], width_m: 0.4, height_m: 0.4, azimuth_deg: 240, elevation_deg: 9, distance_m: 2.6}
  - {image: ../../data/aloeL.jpg, width_m: 0.5, azimuth_deg: 275, elevation_deg: -8, distance_m: 2.8}
  - {color: [40, 40, 200], width_m: 0.35, height_m: 0.35, azimuth_deg: 310, elevation_deg: -3, distance_m: 2.7}
views: [0, 90, 180, 270]
lighting: [{gain: 1.15, offset: 0}, {gain: 0.8, offset: 5}, {gain: 0.95, offset: -5}, {gain: 0.5, offset: 0}]
noise_sigma: 3.0
seed: 4411
