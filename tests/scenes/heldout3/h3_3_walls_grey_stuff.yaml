# Held-out set 3 (written before any search ran on it; do not change after its first run).
# Hard: the sample's SIFT features should not find these targets in the wide image. The sample is
# the desk photo (stuff.jpg) given in GREY: almost all of it a smooth desk top, with a few small
# things on it (a lid, an eraser, a pencil, a lighter) that shrink to a few pixels at 41..48 px; the
# 4 targets are grey prints of it, close to plain grey rectangles in the wide image, on four busy
# colourful photographed walls (toys under a wooden lattice, fruit, graffiti, a yellow palace).
# Saturated plates and colourful photos are far more salient; two grey look-alikes: a plain grey
# plate of the desk's grey, of a target's size and shape, in the empty view 270, and a grey print
# of a building in view 180. Two targets in the dim view 0 (gain 0.5): one low (-12 deg) at 2.5 m,
# one high (8 deg) at 3.6 m 20 deg right of centre; one yawed -25 deg in view 180; one high
# (12 deg) in view 90. View 270 holds no target. Noise 2.5.
name: heldout3-walls-grey-stuff
room:
  walls:
    front: ../../data/rubberwhale1.png
    right: ../../data/fruits.jpg
    back: ../../data/graf3.png
    left: ../../data/home.jpg
  size_m: [9.5, 9.0, 3.3]
  camera_height_m: 1.45
  floor_color: [60, 110, 150]
  ceiling_color: [230, 225, 215]
sample: ../../data/stuff.jpg
sample_grey: true
targets:
  # 320 * 0.36 / 2.5 = 46 px, low, dim view 0
  - {image: ../../data/stuff.jpg, grey: true, width_m: 0.36, azimuth_deg: -10, elevation_deg: -12, distance_m: 2.5}
  # 320 * 0.40 / 3.6 = 36 px nominal (more, 20 deg right of the view-0 centre), high, dim view 0
  - {image: ../../data/stuff.jpg, grey: true, width_m: 0.4, azimuth_deg: 20, elevation_deg: 8, distance_m: 3.6}
  # 320 * 0.40 / 3.0 = 43 px nominal (less, yawed -25 deg)
  - {image: ../../data/stuff.jpg, grey: true, width_m: 0.4, azimuth_deg: 164, elevation_deg: 0, distance_m: 3.0, yaw_deg: -25}
  # 320 * 0.42 / 3.3 = 41 px, high
  - {image: ../../data/stuff.jpg, grey: true, width_m: 0.42, azimuth_deg: 98, elevation_deg: 12, distance_m: 3.3}
distractors:
  - {color: [30, 30, 230], width_m: 0.45, height_m: 0.45, azimuth_deg: 5, elevation_deg: 6, distance_m: 2.6}
  - {image: ../../data/graf1.png, width_m: 0.65, azimuth_deg: -30, elevation_deg: 3, distance_m: 3.0}
  - {color: [30, 220, 240], width_m: 0.4, height_m: 0.4, azimuth_deg: 36, elevation_deg: -9, distance_m: 2.7}
  - {image: ../../data/coffee.png, width_m: 0.5, azimuth_deg: 75, elevation_deg: -5, distance_m: 2.8}
  - {color: [220, 40, 220], width_m: 0.4, height_m: 0.35, azimuth_deg: 115, elevation_deg: -8, distance_m: 2.6}
  - {image: ../../data/hotel_sign.jpg, width_m: 0.55, azimuth_deg: 140, elevation_deg: 8, distance_m: 2.9}
  - {image: ../../data/building.jpg, grey: true, width_m: 0.45, azimuth_deg: 196, elevation_deg: -6, distance_m: 3.1}
  - {color: [40, 200, 60], width_m: 0.4, height_m: 0.4, azimuth_deg: 182, elevation_deg: 11, distance_m: 2.7}
  - {color: [140, 142, 144], width_m: 0.4, height_m: 0.3, azimuth_deg: 262, elevation_deg: 2, distance_m: 3.2}
  - {image: ../../data/scenetext01.jpg, width_m: 0.6, azimuth_deg: 285, elevation_deg: -6, distance_m: 3.0}
  - {color: [0, 140, 255], width_m: 0.45, height_m: 0.35, azimuth_deg: 245, elevation_deg: 10, distance_m: 2.7}
  - {image: ../../data/green_sign.jpg, width_m: 0.5, azimuth_deg: 318, elevation_deg: 7, distance_m: 2.8}
views: [0, 90, 180, 270]
lighting: [{gain: 0.5, offset: 0}, {gain: 1.0, offset: 0}, {gain: 1.15, offset: 0}, {gain: 0.8, offset: 5}]
noise_sigma: 2.5
seed: 43
