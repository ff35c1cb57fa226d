# Held-out set 3 (written before any search ran on it; do not change after its first run).
# Hard: the sample's SIFT features should not find these targets in the wide image. The sample is
# the second tracking-box photo (tracking_box2.png, used by no other room) given in GREY: large
# smooth grey box walls and two small photo prints whose detail (a corridor, a street of facades)
# vanishes at 38..44 px; the 4 targets are grey prints of it, on four busy colourful photographed
# walls (graffiti, a yellow palace under a blue sky, an aloe on patterned wallpaper, a flowered
# HOTEL sign) whose keypoints far outnumber the targets'. Saturated colour plates and colourful
# photos are more salient; two grey look-alikes: a grey facade print (like the prints inside the
# box) of a target's size in the empty view 90, and the grey OpenCV product box in view 180. One
# target 24 deg left of the view-0 centre and low (-10 deg), one high (11 deg) at 3.8 m yawed
# 25 deg in the dim view 180 (gain 0.5), one yawed -15 deg in view 270. View 90 holds no target.
# Noise 3.0.
name: heldout3-walls-grey-tracking-box2
room:
  walls:
    front: ../../data/graf3.png
    right: ../../data/home.jpg
    back: ../../data/aloeL.jpg
    left: ../../data/hotel_sign.jpg
  size_m: [9.0, 10.0, 3.2]
  camera_height_m: 1.4
  floor_color: [70, 100, 140]
  ceiling_color: [210, 220, 235]
sample: ../../data/tracking_box2.png
sample_grey: true
targets:
  # 320 * 0.40 / 3.2 = 40 px
  - {image: ../../data/tracking_box2.png, grey: true, width_m: 0.4, azimuth_deg: 6, elevation_deg: 5, distance_m: 3.2}
  # 320 * 0.29 / 2.7 = 34 px nominal (more, 24 deg left of the view-0 centre), low
  - {image: ../../data/tracking_box2.png, grey: true, width_m: 0.29, azimuth_deg: -24, elevation_deg: -10, distance_m: 2.7}
  # 320 * 0.55 / 3.8 = 46 px nominal (less, yawed 25 deg), high, dim view 180
  - {image: ../../data/tracking_box2.png, grey: true, width_m: 0.55, azimuth_deg: 188, elevation_deg: 11, distance_m: 3.8, yaw_deg: 25}
  # 320 * 0.36 / 3.0 = 38 px nominal, yawed -15 deg
  - {image: ../../data/tracking_box2.png, grey: true, width_m: 0.36, azimuth_deg: 262, elevation_deg: -4, distance_m: 3.0, yaw_deg: -15}
distractors:
  - {color: [30, 30, 230], width_m: 0.45, height_m: 0.45, azimuth_deg: -6, elevation_deg: -9, distance_m: 2.6}
  - {image: ../../data/rubberwhale1.png, width_m: 0.6, azimuth_deg: 28, elevation_deg: 6, distance_m: 2.9}
  - {color: [0, 210, 255], width_m: 0.4, height_m: 0.4, azimuth_deg: -30, elevation_deg: 9, distance_m: 2.7}
  - {image: ../../data/leuvenA.jpg, grey: true, width_m: 0.4, azimuth_deg: 84, elevation_deg: -3, distance_m: 3.2}
  - {image: ../../data/fruits.jpg, width_m: 0.55, azimuth_deg: 108, elevation_deg: 8, distance_m: 2.8}
  - {color: [220, 40, 220], width_m: 0.4, height_m: 0.35, azimuth_deg: 68, elevation_deg: 10, distance_m: 2.6}
  - {image: ../../data/box.png, grey: true, width_m: 0.45, azimuth_deg: 160, elevation_deg: -6, distance_m: 3.0}
  - {color: [40, 200, 40], width_m: 0.45, height_m: 0.4, azimuth_deg: 205, elevation_deg: -8, distance_m: 2.7}
  - {image: ../../data/scenetext01.jpg, width_m: 0.6, azimuth_deg: 240, elevation_deg: 6, distance_m: 3.0}
  - {color: [20, 140, 255], width_m: 0.4, height_m: 0.45, azimuth_deg: 290, elevation_deg: 8, distance_m: 2.7}
  - {image: ../../data/coffee.png, width_m: 0.5, azimuth_deg: 300, elevation_deg: -9, distance_m: 2.8}
views: [0, 90, 180, 270]
lighting: [{gain: 1.05, offset: 0}, {gain: 0.85, offset: 5}, {gain: 0.5, offset: 0}, {gain: 1.2, offset: 0}]
noise_sigma: 3.0
seed: 41
