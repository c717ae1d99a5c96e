# The paper's drone: an LED on a drone flying a random trajectory ~8 m away at up to 20 m/s
# (20 m/s across the view at 8 m is ~4100 px/s with the 8 mm lens).
schema: 1
name: drone
description: Drone random 3-D trajectory at 8 m, up to 20 m/s, outdoor daylight, 5 kbit/s.
duration_us: 500000
seed: 31
camera:
  f_number: 2.8
  focus_distance_m: 8
transmitters:
  - name: drone_led
    led: bright
    bit_rate_hz: 5000
    message_file: ../messages/earendel.txt
    repeats: 0
    motion:
      type: drone
      centre_px: [640, 360]
      range_m: 8
      extent_m: [3, 1.5, 2]
      max_speed_m_s: 20
      max_accel_m_s2: 15
      turn_time_s: 0.4
background:
  illuminance_lux: 0
  daylight_lux: 15000
