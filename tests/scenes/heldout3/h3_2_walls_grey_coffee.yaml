# Held-out set 3 (written before any search ran on it; do not change after its first run).
# Hard: the sample's SIFT features should not find these targets in the wide image. The sample is
# the espresso photo (coffee.png) given in GREY: large smooth areas (cup, saucer, crema) and fine
# wood grain that vanishes at 38..42 px, so its few distinctive keypoints are fine-scale ones; the
# 3 targets are grey prints of it (no red-brown), on four busy colourful photographed walls (fruit,
# graffiti, toys, a street scene). Saturated plates (one of the saucer's red-brown) and colourful
# photos are more salient; two grey look-alikes of round smooth shapes (a grey fruit print, the
# size of a target, in the empty view 0, and a grey aloe-in-a-pot print in view 180). Two targets in
# view 90 (one low at -8 deg yawed 20 deg, one high at 10 deg at 2.6 m, 18 deg left of centre),
# one far (4.0 m) in the dim view 270 (gain 0.55). Views 0 and 180 hold no target. Noise 3.5.
name: heldout3-walls-grey-coffee
room:
  walls:
    front: ../../data/fruits.jpg
    right: ../../data/graf1.png
    back: ../../data/rubberwhale1.png
    left: ../../data/scenetext01.jpg
  size_m: [8.5, 9.5, 3.0]
  camera_height_m: 1.35
  floor_color: [50, 80, 120]
  ceiling_color: [220, 228, 232]
sample: ../../data/coffee.png
sample_grey: true
targets:
  # 320 * 0.45 / 3.5 = 41 px nominal (less, yawed 20 deg), low
  - {image: ../../data/coffee.png, grey: true, width_m: 0.45, azimuth_deg: 95, elevation_deg: -8, distance_m: 3.5, yaw_deg: 20}
  # 320 * 0.28 / 2.6 = 34 px nominal (more, 18 deg left of the view-90 centre), high
  - {image: ../../data/coffee.png, grey: true, width_m: 0.28, azimuth_deg: 72, elevation_deg: 10, distance_m: 2.6}
  # 320 * 0.50 / 4.0 = 40 px, far, dim view 270
  - {image: ../../data/coffee.png, grey: true, width_m: 0.5, azimuth_deg: 282, elevation_deg: 3, distance_m: 4.0}
distractors:
  - {image: ../../data/fruits.jpg, grey: true, width_m: 0.4, azimuth_deg: 10, elevation_deg: 4, distance_m: 3.2}
  - {color: [30, 30, 230], width_m: 0.45, height_m: 0.45, azimuth_deg: -22, elevation_deg: -8, distance_m: 2.6}
  - {image: ../../data/home.jpg, width_m: 0.6, azimuth_deg: 30, elevation_deg: -6, distance_m: 2.9}
  - {color: [30, 220, 240], width_m: 0.4, height_m: 0.35, azimuth_deg: -35, elevation_deg: 11, distance_m: 2.7}
  - {color: [30, 50, 150], width_m: 0.45, height_m: 0.45, azimuth_deg: 112, elevation_deg: 6, distance_m: 2.6}
  - {image: ../../data/hotel_sign.jpg, width_m: 0.55, azimuth_deg: 130, elevation_deg: -4, distance_m: 2.9}
  - {image: ../../data/aloeL.jpg, grey: true, width_m: 0.4, azimuth_deg: 172, elevation_deg: -7, distance_m: 3.0}
  - {color: [220, 40, 220], width_m: 0.4, height_m: 0.4, azimuth_deg: 195, elevation_deg: 9, distance_m: 2.6}
  - {image: ../../data/graf3.png, width_m: 0.65, azimuth_deg: 214, elevation_deg: 2, distance_m: 3.1}
  - {color: [0, 150, 255], width_m: 0.45, height_m: 0.35, azimuth_deg: 258, elevation_deg: -10, distance_m: 2.7}
  - {image: ../../data/green_sign.jpg, width_m: 0.5, azimuth_deg: 305, elevation_deg: 8, distance_m: 2.8}
views: [0, 90, 180, 270]
lighting: [{gain: 1.2, offset: 0}, {gain: 0.9, offset: 0}, {gain: 1.0, offset: 5}, {gain: 0.55, offset: 0}]
noise_sigma: 3.5
seed: 42
