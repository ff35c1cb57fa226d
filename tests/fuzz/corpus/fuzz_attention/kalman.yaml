strategy: B1T1K1
bands: [[200, 255], [100, 200]]
inhibition_radius: 12
distractor_noise_scale: 2.5
kalman:
  q: {cm: 0.02, fm_i: 0.01, fm_c: 0.01, fm_o: 0.005}
  r: 1.0
  p0: {cm: 1, fm_i: 1, fm_c: 1, fm_o: 1}
