# Held-out set 4 (written before any search ran on it; do not change after its first run).
# Hard: small pale COLOUR prints in a small room seen from five unevenly spaced views. The sample is
# the aloe photo (aloeL.jpg) in COLOUR (it was given grey in tests/scenes/heldout2/h2_2): mostly
# pale patterned wallpaper with thin pale-green leaves and a small terracotta pot; the 5 targets are
# colour prints of it 40..61 px wide in the wide image, at 40 px close to a pale greenish rectangle.
# The room is small and low (6.5 x 7.0 x 2.7 m, camera at 1.2 m), its walls busy and colourful (a
# yellow palace under a blue sky, red geraniums over a HOTEL sign, a large green sign, the graffiti
# of graf3). Five views at headings 0, 75, 150, 215, 285 overlap by 15..25 deg; one target stands in
# the overlap of views 150 and 215 (32 and 33 deg off their centres, in front of the green sign) and
# must be counted once. Saturated plates and colourful photos are more salient; look-alikes: a plain
# plate of the print's mean colour (BGR 135, 175, 160) of a target's size and an aloe-green plate in
# the empty view 0, a green plate in view 285. Two targets in the dim view 75 (gain 0.5; one high at
# 11 deg, 36 px nominal; one low, yawed -25 deg), two in view 285 (one low at -12 deg at 2.6 m, one
# high at 10 deg, 36 px nominal). View 0 holds no target. Noise 3.2, seed 26001.
name: heldout4-five-views-small-aloe
room:
  walls:
    front: ../../data/home.jpg
    right: ../../data/hotel_sign.jpg
    back: ../../data/green_sign.jpg
    left: ../../data/graf3.png
  size_m: [6.5, 7.0, 2.7]
  camera_height_m: 1.2
  floor_color: [50, 70, 60]
  ceiling_color: [215, 215, 230]
sample: ../../data/aloeL.jpg
targets:
  # 320 * 0.35 / 3.1 = 36 px nominal (more, 17 deg left of the view-75 centre), high, dim view 75
  - {image: ../../data/aloeL.jpg, width_m: 0.35, azimuth_deg: 58, elevation_deg: 11, distance_m: 3.1}
  # 320 * 0.38 / 2.7 = 45 px nominal (less, yawed -25 deg), low, dim view 75
  - {image: ../../data/aloeL.jpg, width_m: 0.38, azimuth_deg: 88, elevation_deg: -8, distance_m: 2.7, yaw_deg: -25}
  # 320 * 0.36 / 3.0 = 38 px nominal (more: 32 deg right of the view-150 centre, 33 deg left of the view-215 centre), seen in both
  - {image: ../../data/aloeL.jpg, width_m: 0.36, azimuth_deg: 182, elevation_deg: 3, distance_m: 3.0}
  # 320 * 0.45 / 2.6 = 55 px nominal, low, view 285
  - {image: ../../data/aloeL.jpg, width_m: 0.45, azimuth_deg: 300, elevation_deg: -12, distance_m: 2.6}
  # 320 * 0.33 / 2.9 = 36 px nominal (more, 17 deg left of the view-285 centre), high, view 285
  - {image: ../../data/aloeL.jpg, width_m: 0.33, azimuth_deg: 268, elevation_deg: 10, distance_m: 2.9}
distractors:
  # view 0 (no target): a plain plate of the sample's mean colour of a target's size, an aloe-green plate
  - {color: [135, 175, 160], width_m: 0.4, height_m: 0.35, azimuth_deg: -15, elevation_deg: 4, distance_m: 3.0}
  - {color: [60, 170, 80], width_m: 0.4, height_m: 0.4, azimuth_deg: 20, elevation_deg: -9, distance_m: 2.6}
  - {image: ../../data/fruits.jpg, width_m: 0.5, azimuth_deg: -36, elevation_deg: -5, distance_m: 2.8}
  - {color: [30, 30, 230], width_m: 0.4, height_m: 0.4, azimuth_deg: 30, elevation_deg: 11, distance_m: 2.5}
  # view 75 (dim)
  - {color: [0, 230, 255], width_m: 0.35, height_m: 0.35, azimuth_deg: 72, elevation_deg: 0, distance_m: 2.4}
  - {image: ../../data/leuvenA.jpg, width_m: 0.5, azimuth_deg: 105, elevation_deg: 6, distance_m: 2.7}
  - {color: [200, 40, 220], width_m: 0.35, height_m: 0.35, azimuth_deg: 40, elevation_deg: -8, distance_m: 2.5}
  # view 150
  - {image: ../../data/coffee.png, width_m: 0.5, azimuth_deg: 130, elevation_deg: -6, distance_m: 2.7}
  - {color: [0, 100, 250], width_m: 0.4, height_m: 0.4, azimuth_deg: 160, elevation_deg: 10, distance_m: 2.5}
  # view 215
  - {image: ../../data/rubberwhale1.png, width_m: 0.55, azimuth_deg: 228, elevation_deg: -8, distance_m: 2.8}
  - {color: [230, 120, 30], width_m: 0.4, height_m: 0.4, azimuth_deg: 245, elevation_deg: 9, distance_m: 2.5}
  # view 285: a green plate and a colour street sign between the two targets
  - {color: [50, 160, 70], width_m: 0.35, height_m: 0.3, azimuth_deg: 315, elevation_deg: 6, distance_m: 2.6}
  - {image: ../../data/scenetext01.jpg, width_m: 0.5, azimuth_deg: 284, elevation_deg: -4, distance_m: 2.8}
views: [0, 75, 150, 215, 285]
lighting: [{gain: 1.1, offset: 0}, {gain: 0.5, offset: 0}, {gain: 0.8, offset: 5}, {gain: 1.2, offset: -8}, {gain: 0.95, offset: 0}]
noise_sigma: 3.2
seed: 26001
