# navd example configuration. Copy to /etc/navd/navd.yaml and edit.
# Every key is checked: an unknown key, a wrong type or an out-of-range value stops
# `navd run` with exit code 2 and a message naming the key (e.g. devices.dvl.port).

devices:
  imu:                          # Xsens MTi (required)
    port: /dev/ttyUSB0          # prefer a udev symlink, e.g. /dev/xsens
    baudrate: 115200
    rates:                      # output rate per quantity, Hz (0 = off)
      orientation: 100
      acceleration: 100
      rate_of_turn: 100
      magnetic_field: 100
      sample_time_fine: 100
      status_word: 100
  dvl:                          # Water Linked DVL A50/A125 (omit or enabled: false)
    enabled: true
    host: 192.168.194.95
    port: 16171
    reconnect_min_s: 0.5        # TCP reconnect back-off doubles from min to max
    reconnect_max_s: 10.0
    speed_of_sound: 1475.0      # m/s; omit to leave the DVL's own setting
    range_mode: auto            # 'auto', '=N' or 'A<=B' (N 0..4)
    # mounting_rotation_offset: 0.0
    # acoustic_enabled: true
  usbl:                         # Blueprint SeaTrac X150 (omit or enabled: false)
    enabled: true
    port: /dev/ttyUSB1
    baudrate: 115200
    mode: reverse               # 'reverse': ping a fixed beacon; 'relay': fixes from the surface
    beacon_id: 15
    interval_s: 2.0
    timeout_s: 1.0
    beacon:                     # surveyed position of the fixed beacon ('reverse' mode)
      lat_deg: 47.3769
      lon_deg: 8.5417
      depth_m: 2.0

origin:                         # origin of the local NED frame
  lat_deg: 47.3770
  lon_deg: 8.5415
  height_m: 0.0

loop:
  rate_hz: 50
  batch_serial_reads: true      # read IMU and USBL once per tick (fewer wake-ups); the DVL on arrival
  wake_every_tick: false        # false: every tick is stepped, but the loop wakes only for outputs,
                                # the tick before each, new DVL/USBL data, and every 0.1 s at least

fusion:
  mode: enhanced                # 'paper' (the published filter) or 'enhanced'
  # Any field of navd.fusion.config.FusionConfig can be set here (noise levels, gates,
  # timeouts, lever arms); each is type-checked against that class. For example:
  lever_arm_dvl_m: [0.0, 0.0, -0.05]   # IMU to DVL, body FRD (m)
  lever_arm_usbl_m: [0.5, 0.0, 0.05]   # IMU to USBL head, body FRD (m)
  usbl_std_m: 2.0                      # USBL 1-sigma when a fix gives none (m)
  # usbl_station_ned_m: [120.0, -40.0, 0.5]  # 'relay': the surface station, local NED (m);
  #                                    # fixes then weighted as range/cross-range ellipses
  timeout_usbl_s: 15.0                 # no USBL fix for this long: USBL_TIMEOUT

outputs:
  - type: nmea_udp              # to ArduSub: --serialN udpin:0.0.0.0:27000, GPS1_TYPE=5
    host: 192.168.2.2
    port: 27000
    rate_hz: 10                 # 5..10 Hz (ArduPilot GPS_RATE_MS 100..200)
    profile: ardupilot          # 'ardupilot' (DR as q=1) or 'strict' (DR as q=6 / mode E)
    sentences: [GGA, RMC, VTG, HDT, GST, ZDA]
  - type: nmea_udp              # to gpsd: gpsd -N -b udp://0.0.0.0:27002
    host: 127.0.0.1
    port: 27002
    rate_hz: 5
    profile: strict
    sentences: [GGA, RMC, VTG, HDT, GST, ZDA]
  - type: json_udp              # one JSON datagram per epoch
    host: 127.0.0.1
    port: 27001
    rate_hz: 10
    on_aiding: true             # also send the epoch that used a DVL report or USBL fix (low latency)

recorder:
  enabled: true
  directory: /var/lib/navd/recordings   # StateDirectory=navd in the systemd unit
  rotate_mb: 100                # 0 = no size limit
  rotate_s: 3600                # 0 = no age limit
  fsync: interval               # 'never', 'interval' or 'always'
  fsync_interval_s: 5

logging:
  level: info                   # debug, info, warning, error
  format: auto                  # auto: JSON under systemd, readable on a terminal
