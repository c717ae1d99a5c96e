# Two transmitters crossing each other (the paper's failure mode (iii)): opposite linear motions
# that overlap in the middle of the image after ~100 ms. Bright LEDs: with the normal preset at 5 m
# indoors even the oracle reads only half the words (the LEDs are barely above the sensor noise),
# which tests the emulator's dim limit, not the crossing. The receiver tracks the transmitter it
# finds first; `evlink run crossing.yaml --transmitter 1` scores it on B (0 = A, the default).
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
    led: bright
    bit_rate_hz: 5000
    message: "Transmitter A: left to right."
    repeats: 0
    motion: {type: linear, start_px: [440, 350], velocity_px_s: [2000, 0], range_m: 5}
  - name: right_to_left
    led: bright
    bit_rate_hz: 5000
    message: "Transmitter B: right to left."
    repeats: 0
    lead_in_us: 5300
    motion: {type: linear, start_px: [840, 370], velocity_px_s: [-2000, 0], range_m: 5}
background:
  illuminance_lux: 300
