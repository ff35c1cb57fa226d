# Held-out set 2 (written before any search ran on it; do not change after its first run).
# Hard: a box room of four colourful photographed walls (graffiti, toys, fruit, a yellow palace);
# the sample is GREY (the tracking-box photo's luminance) and so are the 4 targets (grey labels):
# no colour cue at all, while the distractors are saturated colour plates and colourful photos,
# plus two grey look-alikes (the grey OpenCV box label and a grey facade photo, like the facade
# prints inside the tracking box). One target 39 deg off the centre of view 0 (near its right
# edge), one high (12 deg) at 4.2 m yawed 25 deg in the dim view 180 (gain 0.5), one low (-14 deg)
# in view 270; view 90 holds no target. Noise 3.0.
name: heldout2-walls-grey-tracking-box
room:
  walls:
    front: ../../data/graf1.png
    right: ../../data/rubberwhale1.png
    back: ../../data/fruits.jpg
    left: ../../data/home.jpg
  size_m: [9.0, 10.0, 3.2]
  camera_height_m: 1.4
  floor_color: [60, 90, 130]
  ceiling_color: [215, 225, 235]
sample: ../../data/tracking_box1.png
sample_grey: true
targets:
  # 320 * 0.60 / 3.4 = 56 px
  - {image: ../../data/tracking_box1.png, grey: true, width_m: 0.6, azimuth_deg: -8, elevation_deg: 6, distance_m: 3.4}
  # 320 * 0.40 / 2.8 = 46 px nominal (about 77 px there), 39 deg off the view-0 centre (near its right edge)
  - {image: ../../data/tracking_box1.png, grey: true, width_m: 0.4, azimuth_deg: 39, elevation_deg: -10, distance_m: 2.8}
  # 320 * 0.75 / 4.2 = 57 px (about 52 px yawed), dim view 180
  - {image: ../../data/tracking_box1.png, grey: true, width_m: 0.75, azimuth_deg: 178, elevation_deg: 12, distance_m: 4.2, yaw_deg: 25}
  # 320 * 0.42 / 3.0 = 45 px, low
  - {image: ../../data/tracking_box1.png, grey: true, width_m: 0.42, azimuth_deg: 262, elevation_deg: -14, distance_m: 3.0}
distractors:
  - {color: [30, 30, 230], width_m: 0.45, height_m: 0.45, azimuth_deg: -30, elevation_deg: -8, distance_m: 2.6}
  - {image: ../../data/box.png, grey: true, width_m: 0.5, azimuth_deg: 15, elevation_deg: -2, distance_m: 3.0}
  - {image: ../../data/coffee.png, width_m: 0.5, azimuth_deg: 60, elevation_deg: 4, distance_m: 2.8}
  - {color: [0, 220, 255], width_m: 0.4, height_m: 0.4, azimuth_deg: 95, elevation_deg: 10, distance_m: 2.7}
  - {image: ../../data/leuvenA.jpg, grey: true, width_m: 0.6, azimuth_deg: 118, elevation_deg: -5, distance_m: 3.2}
  - {image: ../../data/hotel_sign.jpg, width_m: 0.55, azimuth_deg: 150, elevation_deg: 0, distance_m: 2.9}
  - {color: [220, 40, 220], width_m: 0.4, height_m: 0.35, azimuth_deg: 200, elevation_deg: -6, distance_m: 2.6}
  - {image: ../../data/scenetext01.jpg, width_m: 0.6, azimuth_deg: 235, elevation_deg: 6, distance_m: 3.0}
  - {color: [230, 200, 30], width_m: 0.4, height_m: 0.4, azimuth_deg: 290, elevation_deg: 8, distance_m: 2.7}
  - {color: [20, 140, 255], width_m: 0.35, height_m: 0.45, azimuth_deg: 335, elevation_deg: 12, distance_m: 2.8}
views: [0, 90, 180, 270]
lighting: [{gain: 1.1, offset: 0}, {gain: 0.8, offset: 5}, {gain: 0.5, offset: 0}, {gain: 0.9, offset: 0}]
noise_sigma: 3.0
seed: 31
