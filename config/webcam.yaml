# A first step without a head (docs/webcam.md): one USB webcam instead of the stereo pair, the
# telephoto a view of the webcam's frame that a simulated pan-tilt unit turns. Saliency, the
# sample's evidence and SIFT verification run as on a head, on the one view the webcam sees.
#   saccaded --config config/webcam.yaml
#   saccadectl --socket /tmp/saccade-webcam.sock search ./my_object.png --count 2 --wait
control:
  socket: /tmp/saccade-webcam.sock
  group: ""                # "": only your own user (and root) may control it
drivers: {camera: webcam, ptu: sim, base: none}
camera:
  left:
    device: /dev/video0     # or /dev/v4l/by-id/... (v4l2-ctl --list-devices)
    width: 1280             # larger frames give the virtual telephoto more pixels to verify on
    height: 720
    fps: 30
    format: mjpeg           # mjpeg | yuyv (v4l2-ctl --list-formats-ext)
head:
  wide:
    hfov_deg: 70            # the webcam's horizontal field of view (its data sheet, or calibrate)
  telephoto:
    hfov_deg: 20            # the virtual telephoto's field: smaller looks closer, at fewer real pixels
logging: {sink: stderr, level: info}
