# A box room of four photographed walls (a finite room: the walls show parallax too). Three hotel
# signs are the targets; other signs and colour plates distract.
name: office-walls
room:
  walls:
    front: ../../tests/data/aloeL.jpg
    right: ../../tests/data/mrpt_office_0_left.jpg
    back: ../../tests/data/tracking_box1.png
    left: ../../tests/data/leuvenA.jpg
  size_m: [6.5, 7.0, 2.8]
  camera_height_m: 1.3
  floor_color: [60, 80, 100]
  ceiling_color: [225, 230, 230]
sample: ../../tests/data/hotel_sign.jpg
targets:
  - {image: ../../tests/data/hotel_sign.jpg, width_m: 0.5, azimuth_deg: -12, elevation_deg: 4, distance_m: 3.0}
  - {image: ../../tests/data/hotel_sign.jpg, width_m: 0.5, azimuth_deg: 105, elevation_deg: 0, distance_m: 2.9, yaw_deg: -10}
  - {image: ../../tests/data/hotel_sign.jpg, width_m: 0.5, azimuth_deg: 250, elevation_deg: 6, distance_m: 2.7}
distractors:
  - {image: ../../tests/data/scenetext01.jpg, width_m: 0.6, azimuth_deg: 20, elevation_deg: -5, distance_m: 2.8}
  - {color: [20, 20, 240], width_m: 0.4, height_m: 0.4, azimuth_deg: 70, elevation_deg: 10, distance_m: 2.6}
  - {image: ../../tests/data/green_sign.jpg, width_m: 0.5, azimuth_deg: 150, elevation_deg: 2, distance_m: 3.0}
  - {color: [0, 200, 255], width_m: 0.5, height_m: 0.3, azimuth_deg: 200, elevation_deg: -12, distance_m: 2.5}
  - {image: ../../tests/data/rubberwhale1.png, width_m: 0.55, azimuth_deg: 290, elevation_deg: -6, distance_m: 2.9}
  - {color: [200, 50, 200], width_m: 0.35, height_m: 0.35, azimuth_deg: 330, elevation_deg: 12, distance_m: 2.7}
views: [0, 90, 180, 270]
lighting: [{gain: 1.0, offset: 0}, {gain: 0.9, offset: 0}, {gain: 1.05, offset: 5}, {gain: 0.8, offset: 10}]
noise_sigma: 2.5
seed: 7
