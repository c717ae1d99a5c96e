# Rapid hand-held LED motion outdoors in daylight.
schema: 1
name: handheld_outdoor
description: Hand-held jerky motion at 3 m outdoors (20 klux), normal LED at 2.5 kbit/s.
duration_us: 400000
seed: 42
camera:
  f_number: 4
  focus_distance_m: 3
transmitters:
  - name: hand_led
    led: normal
    bit_rate_hz: 2500
    message_file: ../messages/earendel.txt
    repeats: 0
    motion:
      type: handheld
      centre_px: [640, 360]
      range_m: 3
      amplitude_px: 150
      max_speed_px_s: 3000
      max_accel_px_s2: 60000
      jerk_rate_hz: 6
background:
  illuminance_lux: 0
  daylight_lux: 20000
