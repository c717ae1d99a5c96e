# A static bright LED in the middle of the image, 5 m away outdoors, sending a short greeting at
# 5 kHz. Indoors works too since the evk4 preset has a low-light bandwidth floor (200 Hz): with
# `--set led=normal --set background.daylight_lux=0` the normal LED at 300 lux decodes 98.7 % of
# the characters, and 0 % without the floor (`--set emulator.pixel.cutoff_min_hz=1`: a pixel on a
# dim background then relaxes at ~10 Hz after an OFF edge). docs/results.md, "A static LED indoors".
schema: 1
name: static_led
description: Static bright LED at the image centre, 5 m, daylight, UART 7E2 at 5 kbit/s.
duration_us: 200000
seed: 1
camera:
  f_number: 2.8
  focus_distance_m: 5
transmitters:
  - name: beacon
    led: bright
    bit_rate_hz: 5000
    message: "Hello, evlink!"
    repeats: 0            # as many whole messages as fit
    motion:
      type: static
      position_px: [640, 360]
      range_m: 5
background:
  illuminance_lux: 300
  daylight_lux: 10000
