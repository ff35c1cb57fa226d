# Held-out set 2 (written before any search ran on it; do not change after its first run).
# Hard: a lobby with green walls and red benches; the sample is a grey photo of grocery packs
# (OpenCV box_in_scene, grey by nature, given with sample_grey) and the 4 targets are grey prints
# of it, among colourful photos (HOTEL sign, graffiti, toys, coffee), saturated plates and two
# other grey prints (a street sign and desk clutter, both grey). Two targets in the dim view 90
# (gain 0.55): one high (14 deg) at 2.5 m, one low (-9 deg) at 3.8 m; one yawed 30 deg 35 deg left
# of the view-0 centre; one far (4.4 m) in the dim view 270 (gain 0.65). View 180 holds no target.
# Noise 3.0.
name: heldout2-lobby-grey-groceries
room:
  panorama: ../../data/pmndrs_lobby.exr
sample: ../../data/box_in_scene.png
sample_grey: true
targets:
  # 320 * 0.50 / 3.2 = 50 px (about 43 px yawed), 35 deg left of the view-0 centre
  - {image: ../../data/box_in_scene.png, grey: true, width_m: 0.5, azimuth_deg: -35, elevation_deg: -6, distance_m: 3.2, yaw_deg: 30}
  # 320 * 0.45 / 2.5 = 58 px, high, dim view 90
  - {image: ../../data/box_in_scene.png, grey: true, width_m: 0.45, azimuth_deg: 82, elevation_deg: 14, distance_m: 2.5}
  # 320 * 0.60 / 3.8 = 51 px, low, dim view 90
  - {image: ../../data/box_in_scene.png, grey: true, width_m: 0.6, azimuth_deg: 102, elevation_deg: -9, distance_m: 3.8}
  # 320 * 0.62 / 4.4 = 45 px, far, dim view 270
  - {image: ../../data/box_in_scene.png, grey: true, width_m: 0.62, azimuth_deg: 265, elevation_deg: 0, distance_m: 4.4}
distractors:
  - {image: ../../data/hotel_sign.jpg, width_m: 0.55, azimuth_deg: 5, elevation_deg: 4, distance_m: 2.8}
  - {color: [30, 30, 230], width_m: 0.4, height_m: 0.4, azimuth_deg: 30, elevation_deg: -10, distance_m: 2.6}
  - {image: ../../data/graf1.png, width_m: 0.7, azimuth_deg: 60, elevation_deg: 0, distance_m: 3.2}
  - {image: ../../data/scenetext01.jpg, grey: true, width_m: 0.55, azimuth_deg: 125, elevation_deg: 5, distance_m: 3.0}
  - {color: [0, 150, 255], width_m: 0.45, height_m: 0.3, azimuth_deg: 160, elevation_deg: -6, distance_m: 2.7}
  - {image: ../../data/rubberwhale1.png, width_m: 0.55, azimuth_deg: 190, elevation_deg: 6, distance_m: 2.9}
  - {image: ../../data/stuff.jpg, grey: true, width_m: 0.55, azimuth_deg: 225, elevation_deg: -4, distance_m: 3.0}
  - {color: [30, 220, 240], width_m: 0.4, height_m: 0.4, azimuth_deg: 245, elevation_deg: 12, distance_m: 2.7}
  - {image: ../../data/coffee.png, width_m: 0.5, azimuth_deg: 295, elevation_deg: -8, distance_m: 2.8}
  - {color: [220, 40, 220], width_m: 0.35, height_m: 0.35, azimuth_deg: 330, elevation_deg: 10, distance_m: 2.6}
views: [0, 90, 180, 270]
lighting: [{gain: 0.95, offset: 0}, {gain: 0.55, offset: 0}, {gain: 1.2, offset: 0}, {gain: 0.65, offset: 5}]
noise_sigma: 3.0
seed: 33
