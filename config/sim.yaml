# saccaded's default configuration: the simulated world, runs anywhere without hardware.
# Every key is documented in docs/config.md ("## Daemon configuration"); unknown keys, wrong types
# and out-of-range values are refused with file:line:column (exit code 78).

control:
  socket: /run/saccade/control.sock   # overridden by saccaded --socket, or by systemd's socket
  group: ""                           # members (and root) may start, stop, pause, snapshot; "": only
                                      # root and your own user. It must exist: the installed copy
                                      # names saccade, the group the package creates
  socket_mode: "0660"
  max_clients: 32
  max_line_bytes: 4096                # longer request lines are refused and the client dropped
  idle_timeout_s: 300
  max_output_bytes: 1048576           # unread replies/events before a client is dropped
  unread_timeout_s: 30                # half of that unread this long: dropped (told slow_reader)
  reply_timeout_s: 5
  search_reply_timeout_s: 30          # search answers once the sample's SIFT features are ready

threads:
  saliency_workers: 2
  realtime: false                     # SCHED_FIFO with threads.h priorities (needs CAP_SYS_NICE)
  cpus: []                            # CPU affinity for every thread; [] = no pinning
  heartbeat_timeout_s: 2.0            # a thread silent this long withholds WATCHDOG=1
  malloc_arenas: 2                    # glibc malloc arenas (0: glibc default, 8 per CPU)

drivers:
  camera: sim                         # sim | v4l2
  ptu: sim                            # sim | canopen | modbus
  base: sim                           # sim | external | none

sim:
  scene: scenes/default.yaml          # relative to this file
  time_scale: 1.0                     # > 1: the simulated world runs faster than real time
  seed: 0                             # 0: the scene's own noise seed; else replaces it

# The simulated cameras (sizes, fields of view, baseline) are the scene file's head: block; the
# camera.left/right/tele blocks of config/robot.yaml are for drivers.camera: v4l2.
camera:
  frame_pool: 8                       # preallocated frames per stream

# The same ptu: keys as config/robot.yaml (docs/config.md, "Pan-tilt unit"). With all-sim drivers
# the scene's head: block gives the simulated PTU's dynamics; the limits here bind the real
# drivers (and drivers.ptu: sim under real or mixed drivers).
ptu:
  stabilisation_s: 1.0                # upper bound on the wait after a move (the paper: 1 s)
  pan_min_deg: -170
  pan_max_deg: 170
  tilt_min_deg: -30
  tilt_max_deg: 30
  max_speed_deg_s: 120
  move_timeout_s: 5

saliency:
  output_level: 4
  gabor_wavelength: 4
  gabor_sigma: 1.5
  gabor_size: 5
  orientation_cm: itti   # itti: N(.) per orientation; joint: one N(.) over all 24 (docs/model.md)

attention:
  bands: [[200, 255], [150, 200], [100, 150], [50, 100]]   # [Tmin, Tmax), descending, disjoint
  min_region_px: 256                  # input-image pixels
  max_candidates: 5                   # per band (the paper: every region; 1000)
  lower_bands: true                   # a band without a target hands over to the next (false: the paper's Fig. 9)
  scale_to_unfixated: false           # bands relative to the map's maximum (true: to its maximum not yet fixated)

kalman:                               # eqs. 6-10: Q = q I, R = rho/n^2 per group, P0 = p0 I
  q: 0.02
  r: 1.0
  p0: 1.0

verify:
  min_inliers: 15
  max_attempts: 10                    # extractions and matchings per candidate (sec. 4.1)
  ratio: 0.75
  max_features: 1500
  ransac_px: 3.0
  max_sample_side: 1024               # a larger sample is downscaled to this long side first (0: never)
  max_sample_pixels: 40000000         # a sample declaring more pixels is refused before decoding

search:
  strategy: B1T1K1                    # B0T0K0 | B1T0K0 | B1T1K0 | B1T1K1 | B1T1K1D (Tab. 1)
  sample_evidence: true               # top-down strategies: SIFT votes for the sample in the wide image
  evidence_weight: 0.5                #   object map = (1 - t) S/max S + t min(1, E/evidence_full)
  evidence_full: 6                    #   votes
  evidence_min: 3                     #   votes a candidate needs in the first pass
  evidence_weak: 1                    #   votes it needs in the second pass
  cues: true                          # appearance cues: the sample's NCC, verified targets as exemplars
  cue_min: 0.6                        #   a cue peak worth a fixation (NCC)
  exemplar_min: 0.6                   #   an exemplar peak worth a fixation (NCC)
  complete: true                      # after the candidates, cover the views with telephoto tiles
  coverage_target_fraction: 0         #   tiles abut (0) or overlap so that targets up to ~this share of the field lie inside one
  coverage_ptu_accuracy_deg: 0.25     #   the PTU's aiming error: neighbouring tiles overlap by twice this
  coverage_min_new: 0.1               #   a tile is fixated when this share of it was never seen
  coverage_verify_attempts: 2         #   frames verified per tile
  lap: evidence                       # one lap: evidence | votes | cues | all; each other pass is a planned return
  second_look: true                   # a near miss is re-centred and verified with affine simulation
  max_time_s: 170                     # robot-time budget (turns, saccades, waits, computation; 0: none)
  contribution_region: outline        # eqs. 2, 3 over the verified outline | candidate_box (the paper's Fig. 4)
  contribution_cms: retuned           # CMs the eq.-5 FM weights make | measured (the current CMs)
  views: 4
  rotate_deg: 90
  max_fixations: 1000                 # the second bound (a complete search of 4 views is ~300 tiles)
  timeout_s: 3600
  output_dir: ""                      # pictures per fixation and view, e.g. /var/lib/saccade ("" off)


metrics:                              # Prometheus (docs/protocol.md, "Metrics")
  textfile: ""                        # e.g. /var/lib/prometheus/node-exporter/saccade.prom ("" off)
  interval_s: 5                       # rewritten (temporary file, then rename) this often
logging:
  level: info
  sink: auto                          # auto: the journal under systemd, else stderr
