name: x
room: {panorama: missing.png}
sample: sample.png
targets: []
