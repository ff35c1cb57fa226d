room: {panorama: pano.png}
sample: sample.png
targets:
  - {image: plate.png, width_m: -1, azimuth_deg: 999}
