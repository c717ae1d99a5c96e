# A static normal LED in the middle of the image, 5 m away, sending a short greeting at 5 kHz.
schema: 1
name: static_led
description: Static LED at the image centre, 5 m, indoor light, UART 7E2 at 5 kbit/s.
duration_us: 200000
seed: 1
camera:
  f_number: 2.8
  focus_distance_m: 5
transmitters:
  - name: beacon
    led: normal
    bit_rate_hz: 5000
    message: "Hello, evlink!"
    repeats: 0            # as many whole messages as fit
    motion:
      type: static
      position_px: [640, 360]
      range_m: 5
background:
  illuminance_lux: 300
