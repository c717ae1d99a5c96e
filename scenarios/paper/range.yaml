# Range experiment base: an LED held (gently moving) at range_m outdoors in daylight, the
# reference conditions of the LED preset calibration (docs/scenarios.md): f/2.8, 10 klux on an
# 18 % grey background. range_sweep.yaml runs 2-60 m for the bright LED at 1 kHz and the normal
# LED at 1, 2.5, 5 and 10 kHz.
schema: 1
name: range
description: LED at range_m with small hand-held motion, outdoor daylight, f/2.8 focused at 20 m.
duration_us: 400000
seed: 21
camera:
  f_number: 2.8
  focus_distance_m: 20
transmitters:
  - name: range_led
    led: normal
    bit_rate_hz: 1000
    message_file: ../messages/earendel.txt
    repeats: 0
    lead_in_us: 0             # blinking from t = 0, as on the disk (disk.yaml says why)
    motion:
      type: handheld
      centre_px: [640, 360]
      range_m: 12
      amplitude_px: 30
      max_speed_px_s: 400
      max_accel_px_s2: 8000
      jerk_rate_hz: 2
background:
  illuminance_lux: 0
  daylight_lux: 10000
