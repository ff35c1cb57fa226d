# saccaded on a real head: a template. Copy it to /etc/saccade/robot.yaml and fill in what your
# hardware is (device names, CAN node ids or the Modbus register map, counts per degree, limits).
# Keys not listed keep their defaults; docs/config.md documents every key ("## Daemon
# configuration", "## Cameras", "## Pan-tilt unit", "## Hardware engine"). `saccaded --check-config
# -c robot.yaml` validates the file without touching any device. Unknown keys, wrong types and
# out-of-range values are refused with file:line:column (exit code 78).
#
# The head: a wide-angle stereo pair (left, right) that sees the room, and a telephoto camera on a
# pan-tilt unit (PTU) that looks closely at one place at a time; the whole head turns on a robot
# base between views.

drivers:
  camera: v4l2                        # sim | v4l2
  ptu: canopen                        # sim | canopen | modbus (the matching block below is used)
  base: external                      # sim | external (an outside controller turns it) | none
                                      # external: a rotate_request event on the control socket,
                                      # answered by base_confirm (docs/protocol.md)

# ---- Cameras: three V4L2 devices. Use stable names: /dev/v4l/by-id/... follows a camera to any
# USB port (by serial number), /dev/v4l/by-path/... follows the port; /dev/videoN changes with
# enumeration order. `ls -l /dev/v4l/by-id/` lists them; `v4l2-ctl -d DEV --list-formats-ext`
# lists sizes, rates and formats; `v4l2-ctl -d DEV -L` the controls and their ranges. Controls left
# out keep the camera's own (usually automatic) setting; a value outside the camera's range makes
# the daemon refuse to start (a camera is never commanded outside its limits).
camera:
  left:
    device: /dev/v4l/by-id/usb-ELP_Stereo_Left_SN0001-video-index0
    width: 640
    height: 480
    fps: 30
    format: mjpeg                     # mjpeg | yuyv
    exposure: 150                     # V4L2_CID_EXPOSURE_ABSOLUTE, units of 100 us (15 ms)
    gain: 32
    white_balance: 4600               # kelvin; the same on both wide cameras keeps colours equal
  right:
    device: /dev/v4l/by-id/usb-ELP_Stereo_Right_SN0002-video-index0
    width: 640
    height: 480
    fps: 30
    format: mjpeg
    exposure: 150
    gain: 32
    white_balance: 4600
  tele:
    device: /dev/v4l/by-id/usb-Arducam_12MP_Tele_SN0003-video-index0
    width: 1920
    height: 1080
    fps: 30
    format: mjpeg
    exposure: 80                      # short: the telephoto view blurs with the smallest motion
    gain: 48
    # white_balance: unset = automatic
  frame_pool: 8                       # preallocated frames per stream

# ---- Pan-tilt unit ---------------------------------------------------------------------------
ptu:
  stabilisation_s: 1.0                # upper bound on the wait after target reached (paper: 1 s)
  stabilisation_early_exit: true      # end earlier once telephoto frames are steady...
  stabilisation_min_s: 0.1            # ...but not before this
  stabilisation_threshold: 0.01       # mean |frame difference| / 255 counted as steady
  stabilisation_steady_pairs: 2       # consecutive steady frame pairs needed
  pan_min_deg: -170                   # limits: a target outside is never sent to the drives
  pan_max_deg: 170
  tilt_min_deg: -30
  tilt_max_deg: 60
  limit_policy: reject                # reject (an error for the caller) | clamp (nearest pose inside)
  max_speed_deg_s: 90                 # profile velocity of both axes
  accel_deg_s2: 360                   # profile acceleration and deceleration
  target_tolerance_deg: 0.05
  move_timeout_s: 5                   # a move not reached by then is a fault

  # CiA 402 drives on CANopen, one node per axis, profile position mode. The interface must be up:
  #   ip link set can0 up type can bitrate 1000000
  canopen:
    interface: can0
    pan:
      node_id: 1
      counts_per_degree: 1137.778     # e.g. 4096-count encoder x 100:1 gear / 360 deg
      zero_offset_counts: 0           # drive position at 0 deg (the head looking straight ahead)
    tilt:
      node_id: 2
      counts_per_degree: -1137.778    # negative: the drive counts the other way
      zero_offset_counts: 0
    sdo_timeout_ms: 100               # per SDO request
    sdo_retries: 2                    # more tries after a timeout
    state_timeout_ms: 500             # per power-state change and set-point acknowledge
    heartbeat_producer_ms: 100        # written to each node's 0x1017
    heartbeat_consumer_ms: 350        # a node silent longer is lost: the PTU faults
    use_tpdo: true                    # statusword + position from TPDO1 (drive default mapping),
                                      # false: poll them by SDO

  # Register-mapped servo drives on Modbus RTU (RS-485) or TCP. The map below is the one
  # tools/saccade-ptu-sim serves; addresses are 0-based protocol addresses.
  modbus:
    transport: rtu                    # rtu | tcp
    device: /dev/serial/by-id/usb-FTDI_FT232R_USB_UART_A10K1234-if00-port0
    baud: 115200
    parity: N                         # N | E | O
    data_bits: 8
    stop_bits: 1
    host: 192.168.10.20               # tcp
    port: 502
    slave_id: 1
    response_timeout_ms: 100          # per try
    retries: 2                        # more tries after a timeout, CRC or framing error
    state_timeout_ms: 500
    status_poll_interval_ms: 20       # status registers read at most this often between calls
    word_order: high_first            # 32-bit values: high_first | low_first
    fault_reset: {table: coil, address: 4}
    status_bits: {enabled: 0, moving: 1, reached: 2, fault: 3}
    pan:
      enable: {table: coil, address: 0}     # coil | holding (written 1 / 0)
      halt: {table: coil, address: 2}       # null: stop() re-targets the actual position
      target: 0                             # holding registers, int32 counts
      actual: {table: input, address: 0}    # input | holding, int32 counts
      status: {table: input, address: 4}
      velocity: 4                           # holding registers, uint32 counts/s; null: none
      counts_per_degree: 100
      zero_offset_counts: 0
    tilt:
      enable: {table: coil, address: 1}
      halt: {table: coil, address: 3}
      target: 2
      actual: {table: input, address: 2}
      status: {table: input, address: 5}
      velocity: 6
      counts_per_degree: 100
      zero_offset_counts: 0

# ---- Head calibration (drivers.camera: v4l2) ---------------------------------------------------
# The same keys as a scene file's head: block; the image sizes are what the cameras negotiated.
# The wide pair must deliver rectified images (same intrinsics, parallel optical axes), or
# camera.rectification (written by `saccade-calib stereo`, docs/calibration.md) rectifies them; with
# it, drop head.wide: its two keys then come from the calibration. Frames: x right, y down,
# z forward; the head origin is the baseline's middle.
head:
  wide:
    hfov_deg: 90                      # horizontal field of view of both wide cameras
    baseline_m: 0.12                  # left-to-right optical centre distance
  telephoto:
    hfov_deg: 12                      # of the telephoto camera at its working zoom
    offset_m: [0, -0.04, 0.05]        # its optical centre from the PTU axes' intersection (tilted frame)
  ptu:
    origin_m: [0, -0.10, 0]           # the PTU axes' intersection in the head frame (10 cm above)

# ---- Robot base --------------------------------------------------------------------------------
base:
  external_timeout_s: 60              # external: the outside controller must confirm within this
  seconds_per_90_deg: 5.0             # sim: the paper's T4 = 20 s for 4 x 90 degrees
  settle_s: 0.5

search:
  views: 4
  rotate_deg: 90
