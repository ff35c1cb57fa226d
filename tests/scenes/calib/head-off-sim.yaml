# saccaded on the simulated world of head-off.yaml, with saccaded's default head: (what a head
# that was never calibrated assumes). saccade-calib head -c this file finds the true one.
drivers: {camera: sim, ptu: sim, base: sim}
sim:
  scene: head-off.yaml
