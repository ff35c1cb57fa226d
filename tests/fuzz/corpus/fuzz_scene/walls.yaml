name: walls-room
room:
  walls: {front: wall.jpg, right: wall.jpg, back: wall.jpg, left: wall.jpg}
  size_m: [6, 5, 2.8]
  camera_height_m: 1.3
  floor_color: [70, 90, 110]
  ceiling_color: [225, 230, 230]
sample: sample.png
targets:
  - {image: plate.png, width_m: 0.5, azimuth_deg: 0, elevation_deg: 0, distance_m: 2.0}
views: [0, 180]
