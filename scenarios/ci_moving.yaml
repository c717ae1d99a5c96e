# Small and quick, for CI sweeps (scenarios/ci_sweep.yaml): a 320x240 sensor, 300 ms, a bright
# LED 2 m away circling 160 px across, outdoors, a short message repeated so that a receiver that
# acquires late still finds message starts.
schema: 1
name: ci_moving
description: CI - a 320x240 sensor, a bright LED at 2 m on a 160 px circle at 2000 px/s, 5 kbit/s, short repeated message.
duration_us: 300000
seed: 5
camera:
  width_px: 320
  height_px: 240
  f_number: 2.8
  focus_distance_m: 2
transmitters:
  - name: ci
    led: bright
    bit_rate_hz: 5000
    message: "evlink CI: moving LED"
    repeats: 0
    motion:
      type: circular
      centre_px: [160, 120]
      diameter_px: 160
      speed_px_s: 2000
      range_m: 2
background:
  illuminance_lux: 500
  daylight_lux: 20000
render:
  renderer: analytic
