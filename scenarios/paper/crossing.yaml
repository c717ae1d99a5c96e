# Two transmitters crossing each other (the paper's failure mode (iii)): opposite linear motions
# that overlap in the middle of the image after ~100 ms.
schema: 1
name: crossing
description: Two LEDs at 5 m moving in opposite directions at 2000 px/s, crossing at t = 100 ms.
duration_us: 200000
seed: 61
camera:
  f_number: 2.8
  focus_distance_m: 5
transmitters:
  - name: left_to_right
    led: normal
    bit_rate_hz: 5000
    message: "Transmitter A: left to right."
    repeats: 0
    motion: {type: linear, start_px: [440, 350], velocity_px_s: [2000, 0], range_m: 5}
  - name: right_to_left
    led: normal
    bit_rate_hz: 5000
    message: "Transmitter B: right to left."
    repeats: 0
    lead_in_us: 5300
    motion: {type: linear, start_px: [840, 370], velocity_px_s: [-2000, 0], range_m: 5}
background:
  illuminance_lux: 300
