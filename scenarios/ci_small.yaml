# Small and fast, for CI: a 320x240 sensor, 20 ms, a bright LED drifting slowly at 10 kbit/s.
schema: 1
name: ci_small
description: Tiny sensor, 20 ms, one LED moving at 500 px/s, 10 kbit/s UART 8N1.
duration_us: 20000
seed: 7
camera:
  width_px: 320
  height_px: 240
  f_number: 4
  focus_distance_m: 2
transmitters:
  - name: ci
    led: bright
    bit_rate_hz: 10000
    framing: uart_8n1_lsb
    message: "CI ok"
    lead_in_us: 2000
    motion:
      type: linear
      start_px: [150, 120]
      velocity_px_s: [500, 0]
      range_m: 2
background:
  illuminance_lux: 500
render:
  renderer: analytic
