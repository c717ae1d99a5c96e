# A static bright LED in the middle of the image, 5 m away outdoors, sending a short greeting at
# 5 kHz. Outdoors on purpose: with the evk4 preset a pixel relaxes at the bandwidth of its own
# light (f_c ∝ photocurrent), so after an OFF edge a pixel on a dim indoor background (≈ 2 lux at
# the sensor: f_c ≈ 10 Hz) stays high for milliseconds and a static LED blinking at kHz rates
# gives almost no events after its first edge (measured: 0 % characters with the normal LED at
# 300 lux). docs/results.md ("A static LED indoors") has the numbers and the open calibration.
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
