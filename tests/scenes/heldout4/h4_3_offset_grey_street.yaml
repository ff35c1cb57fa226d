# Held-out set 4 (written before any search ran on it; do not change after its first run).
# Hard: a grey street among grey streets and facades. The sample is the Leuven street photo
# (leuvenA.jpg, a colour sample in tests/scenes/heldout/h7) given in GREY: cobbles, brick houses and
# a grey sky, a dark mid-grey print whose fine repeated texture (bricks, cobbles, windows) blurs at
# 45..69 px; the 4 targets are grey prints of it, on four busy colourful walls (the graffiti of
# graf3, an aloe on patterned wallpaper, an office with a wall-sized checkerboard, fruit). The views
# are turned by -30 deg (headings -30, 60, 150, 240), so no view faces a wall squarely: each has a
# room corner 12..18 deg off its centre. Saturated plates and colourful photos are more salient;
# grey look-alikes of a target's size: a grey palace facade in view -30, a grey building and a plain
# plate of about the print's grey (100) in the empty view 150, a grey street-sign scene in view 240.
# One target 22 deg left of the view -30 centre, two in the dim view 60 (gain 0.5; one low at -10
# deg, one high at 13 deg, far at 4.0 m and yawed 25 deg), one yawed -30 deg in front of the room
# corner 12 deg left of the view-240 centre. View 150 holds no target. Noise 2.5, seed 77.
name: heldout4-offset-grey-street
room:
  walls:
    front: ../../data/graf3.png
    right: ../../data/aloeL.jpg
    back: ../../data/mrpt_office_0_left.jpg
    left: ../../data/fruits.jpg
  size_m: [9.0, 8.0, 3.6]
  camera_height_m: 1.6
  floor_color: [30, 45, 60]
  ceiling_color: [205, 230, 240]
sample: ../../data/leuvenA.jpg
sample_grey: true
targets:
  # 320 * 0.70 / 3.8 = 59 px nominal (more, 22 deg left of the view-330 centre)
  - {image: ../../data/leuvenA.jpg, grey: true, width_m: 0.7, azimuth_deg: -52, elevation_deg: 4, distance_m: 3.8}
  # 320 * 0.45 / 3.0 = 48 px nominal, low, dim view 60
  - {image: ../../data/leuvenA.jpg, grey: true, width_m: 0.45, azimuth_deg: 45, elevation_deg: -10, distance_m: 3.0}
  # 320 * 0.50 / 4.0 = 40 px nominal (yawed 25 deg, 24 deg right of the view-60 centre), high, far, dim view 60
  - {image: ../../data/leuvenA.jpg, grey: true, width_m: 0.5, azimuth_deg: 84, elevation_deg: 13, distance_m: 4.0, yaw_deg: 25}
  # 320 * 0.55 / 3.4 = 52 px nominal (less, yawed -30 deg), view 240
  - {image: ../../data/leuvenA.jpg, grey: true, width_m: 0.55, azimuth_deg: 228, elevation_deg: -3, distance_m: 3.4, yaw_deg: -30}
distractors:
  # view 330: a grey print of a palace facade
  - {color: [30, 30, 235], width_m: 0.45, height_m: 0.45, azimuth_deg: -28, elevation_deg: 9, distance_m: 2.6}
  - {image: ../../data/coffee.png, width_m: 0.55, azimuth_deg: -66, elevation_deg: -6, distance_m: 2.8}
  - {image: ../../data/home.jpg, grey: true, width_m: 0.5, azimuth_deg: -10, elevation_deg: -8, distance_m: 3.0}
  - {color: [0, 200, 255], width_m: 0.4, height_m: 0.35, azimuth_deg: 2, elevation_deg: 12, distance_m: 2.7}
  # view 60 (dim)
  - {image: ../../data/hotel_sign.jpg, width_m: 0.55, azimuth_deg: 28, elevation_deg: 6, distance_m: 2.9}
  - {color: [0, 230, 255], width_m: 0.4, height_m: 0.4, azimuth_deg: 62, elevation_deg: 2, distance_m: 2.6}
  - {image: ../../data/rubberwhale1.png, width_m: 0.6, azimuth_deg: 72, elevation_deg: -11, distance_m: 3.1}
  - {color: [220, 40, 220], width_m: 0.35, height_m: 0.35, azimuth_deg: 98, elevation_deg: -8, distance_m: 2.7}
  # view 150 (no target): a grey print of a building and a plain plate of the sample's grey, both of a target's size
  - {image: ../../data/building.jpg, grey: true, width_m: 0.5, azimuth_deg: 140, elevation_deg: 2, distance_m: 3.2}
  - {color: [100, 100, 100], width_m: 0.45, height_m: 0.34, azimuth_deg: 168, elevation_deg: -9, distance_m: 3.0}
  - {color: [40, 190, 60], width_m: 0.4, height_m: 0.4, azimuth_deg: 122, elevation_deg: 11, distance_m: 2.7}
  - {image: ../../data/green_sign.jpg, width_m: 0.5, azimuth_deg: 185, elevation_deg: 8, distance_m: 2.9}
  # view 240: a grey print of a street scene
  - {image: ../../data/scenetext01.jpg, grey: true, width_m: 0.55, azimuth_deg: 255, elevation_deg: 9, distance_m: 3.0}
  - {color: [0, 120, 255], width_m: 0.4, height_m: 0.35, azimuth_deg: 210, elevation_deg: 10, distance_m: 2.7}
  - {image: ../../data/graf1.png, width_m: 0.55, azimuth_deg: 270, elevation_deg: -7, distance_m: 2.9}
  - {color: [220, 90, 20], width_m: 0.35, height_m: 0.35, azimuth_deg: 236, elevation_deg: -14, distance_m: 2.6}
views: [-30, 60, 150, 240]
lighting: [{gain: 1.0, offset: 0}, {gain: 0.5, offset: 0}, {gain: 1.1, offset: 0}, {gain: 0.85, offset: -5}]
noise_sigma: 2.5
seed: 77
