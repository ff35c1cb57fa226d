# Held-out set 4 (written before any search ran on it; do not change after its first run).
# Hard: a grey photo whose only distinctive structure is a fine pattern. The sample is the first
# OpenCV stereo-calibration photo (calibration/left01.jpg, the sample of no earlier room; none of
# the other calibration photos, views of the same board, is in this room) given in GREY: a person at
# a desk holding a 9x6-corner chessboard that covers about half of the print's width; the 4 targets
# are grey prints of it 49..77 px wide, so the board is 25..40 px across and its squares 2.5..4 px,
# and the rest is a dim grey lab (monitor, keyboard, striped shirt). The four views are centred on
# the room's CORNERS (headings 45, 135, 225, 315): every view sees two busy colourful walls (fruit,
# a street sign, graffiti, a coffee cup) meeting at its centre. Saturated plates and colourful
# photos are more salient; look-alikes of a target's size: a grey print of another checkerboard
# photo (the MRPT office board) in the empty view 135, a plain plate of the sample's mean grey (124)
# and shape in the dim view 225, a grey print of grocery packs in view 315. Two targets in view 45
# (one 36 deg left of centre, near the view's edge, and low, one high 25 deg right of centre), one
# far (4.2 m) yawed 30 deg on the grey part of the graffiti in the dim view 225 (gain 0.5), one low
# (-12 deg) yawed -20 deg in view 315. View 135 holds no target. Noise 3.5, seed 1907.
name: heldout4-corners-grey-chessboard
room:
  walls:
    front: ../../data/fruits.jpg
    right: ../../data/scenetext01.jpg
    back: ../../data/graf1.png
    left: ../../data/coffee.png
  size_m: [10.0, 8.5, 3.0]
  camera_height_m: 1.3
  floor_color: [95, 85, 70]
  ceiling_color: [235, 235, 225]
sample: ../../data/calibration/left01.jpg
sample_grey: true
targets:
  # 320 * 0.50 / 3.2 = 50 px nominal (more, 36 deg left of the view-45 centre), low
  - {image: ../../data/calibration/left01.jpg, grey: true, width_m: 0.5, azimuth_deg: 9, elevation_deg: -6, distance_m: 3.2}
  # 320 * 0.50 / 3.0 = 53 px nominal (more, 25 deg right of the view-45 centre), high
  - {image: ../../data/calibration/left01.jpg, grey: true, width_m: 0.5, azimuth_deg: 70, elevation_deg: 11, distance_m: 3.0}
  # 320 * 0.70 / 4.2 = 53 px nominal (less, yawed 30 deg), far, dim view 225
  - {image: ../../data/calibration/left01.jpg, grey: true, width_m: 0.7, azimuth_deg: 212, elevation_deg: 2, distance_m: 4.2, yaw_deg: 30}
  # 320 * 0.50 / 2.7 = 59 px nominal (more, 23 deg right of the view-315 centre; yawed -20 deg), low
  - {image: ../../data/calibration/left01.jpg, grey: true, width_m: 0.5, azimuth_deg: 338, elevation_deg: -12, distance_m: 2.7, yaw_deg: -20}
distractors:
  # view 45
  - {image: ../../data/rubberwhale1.png, width_m: 0.6, azimuth_deg: 50, elevation_deg: 3, distance_m: 2.9}
  - {color: [25, 25, 235], width_m: 0.4, height_m: 0.4, azimuth_deg: 12, elevation_deg: 9, distance_m: 2.6}
  - {color: [0, 230, 250], width_m: 0.35, height_m: 0.4, azimuth_deg: 84, elevation_deg: -10, distance_m: 2.7}
  # view 135 (no target): another checkerboard photo in grey, of a target's size
  - {image: ../../data/mrpt_office_0_left.jpg, grey: true, width_m: 0.6, azimuth_deg: 150, elevation_deg: -2, distance_m: 3.2}
  - {image: ../../data/aloeL.jpg, width_m: 0.5, azimuth_deg: 118, elevation_deg: 8, distance_m: 2.8}
  - {color: [210, 40, 230], width_m: 0.4, height_m: 0.35, azimuth_deg: 172, elevation_deg: -10, distance_m: 2.6}
  - {image: ../../data/green_sign.jpg, width_m: 0.5, azimuth_deg: 100, elevation_deg: -8, distance_m: 3.0}
  # view 225 (dim): a plain plate of the sample's mean grey, of a target's size and shape
  - {color: [124, 124, 124], width_m: 0.55, height_m: 0.41, azimuth_deg: 246, elevation_deg: 7, distance_m: 3.2}
  - {color: [230, 110, 20], width_m: 0.4, height_m: 0.4, azimuth_deg: 192, elevation_deg: 12, distance_m: 2.6}
  - {image: ../../data/home.jpg, width_m: 0.6, azimuth_deg: 262, elevation_deg: -6, distance_m: 3.0}
  # view 315: a grey print of grocery packs
  - {image: ../../data/box_in_scene.png, grey: true, width_m: 0.55, azimuth_deg: 290, elevation_deg: 5, distance_m: 3.0}
  - {color: [240, 220, 0], width_m: 0.4, height_m: 0.4, azimuth_deg: 318, elevation_deg: 10, distance_m: 2.7}
  - {image: ../../data/leuvenA.jpg, width_m: 0.6, azimuth_deg: 352, elevation_deg: 4, distance_m: 3.1}
views: [45, 135, 225, 315]
lighting: [{gain: 0.9, offset: 0}, {gain: 1.2, offset: -5}, {gain: 0.5, offset: 0}, {gain: 0.75, offset: 8}]
noise_sigma: 3.5
seed: 1907
