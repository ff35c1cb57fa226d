name: head
room: {panorama: pano.png}
sample: sample.png
targets:
  - {image: plate.png, width_m: 0.3, azimuth_deg: 45, elevation_deg: 10, distance_m: 1.5, yaw_deg: -30}
head:
  wide: {width: 320, height: 240, hfov_deg: 80, baseline_m: 0.2}
  telephoto: {width: 640, height: 480, hfov_deg: 8, offset_m: [0, -0.05, 0.06], exposure_s: 0.01}
  ptu: {max_velocity_dps: 90, pan_min_deg: -120, pan_max_deg: 120, tilt_min_deg: -30, tilt_max_deg: 40, ringing_amplitude_deg_per_dps: 0.01, ringing_frequency_hz: 4, ringing_damping_per_s: 3}
  base: {rotation_dps: 18, settle_s: 0.5}
