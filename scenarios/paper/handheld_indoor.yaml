# Rapid hand-held LED motion indoors, in front of a textured wall (rendered with OSMesa).
schema: 1
name: handheld_indoor
description: Hand-held jerky motion at 1.5 m in front of a brick wall 4 m away, 300 lux, 5 kbit/s.
duration_us: 300000
seed: 41
camera:
  f_number: 2.8
  focus_distance_m: 1.5
transmitters:
  - name: hand_led
    led: normal
    bit_rate_hz: 5000
    message_file: ../messages/earendel.txt
    repeats: 0
    motion:
      type: handheld
      centre_px: [640, 360]
      range_m: 1.5
      amplitude_px: 200
      max_speed_px_s: 4000
      max_accel_px_s2: 80000
      jerk_rate_hz: 8
background:
  illuminance_lux: 300
  texture:
    file: ../textures/brick_wall.png
    distance_m: 4
    width_m: 4.5
render:
  renderer: auto
  supersample: 4
  max_aperture_samples: 32
