# Wang et al. 2022 (IROS), "bright-led-outdoor/504hz_100m": a static bright LED beacon 100 m from a
# static event camera, outdoors in daylight, sending Sonnet 18 once at 504 bit/s, UART 7E2
# MSB-first. Twin of ../shared/data/wang2022/504hz_100m.csv.gz for `evlink compare-real`.
# Every assumption, with its source, is listed in docs/sim-to-real.md; in short:
# - message, framing, bit rate, range, outdoor light: the recording's README (sources: the
#   authors' encoder and file names);
# - camera: EVK4 geometry with the 8 mm f/2.8 default lens behind a neutral-density filter ND 3.0
#   (transmission 0.001); the camera, lens and filter are not in the recording's documentation.
#   The filter is inferred: the recorded pixels answer ON and OFF edges alike and slowly, as the
#   evk4 photoreceptor does only under its 50 lux low-light knee (docs/sim-to-real.md);
# - LED brightness, its light's fluctuation and the spot size: not published; set so that the
#   emulated stream has the real one's event counts and their spread (docs/sim-to-real.md).
#   The spot blur stands for the halo of a bright LED seen through real optics, which makes the
#   whole 7 × 7 pooling box fire;
# - pixel: the evk4 preset, unchanged (no emulator section), as in every scenario;
# - estimator section: the decoder settings both streams are decoded with (the paper's thresholds).
schema: 1
name: wang2022_504hz_100m
description: Static bright LED at 100 m in daylight, Sonnet 18 at 504 bit/s, UART 7E2 (Wang et al. 2022 twin).
# 20 idle bits of lead-in + 618 × 11 bits + 40 idle bits at 1984 µs.
duration_us: 13610000
seed: 100
camera:
  f_number: 2.8
  focus_distance_m: 100
  lens_transmission: 0.001        # inferred: ND 3.0 filter, see the header
  lens_blur_sigma_px: 2.0         # calibrated: spot halo, see the header
transmitters:
  - name: beacon
    led: {type: custom, intensity_cd: 25000, emitter_diameter_mm: 10}   # calibrated, see the header
    bit_rate_hz: 504
    framing: uart_7e2_msb
    # calibrated: the beacon's light at the camera fluctuates from edge to edge (scintillation
    # over the sunlit path), which spreads the real events per bit; see the header
    scintillation_sigma: 0.3
    scintillation_hz: 100
    message_file: ../messages/sonnet18.txt
    repeats: 1
    motion:
      type: static
      position_px: [640, 360]
      range_m: 100
background:
  illuminance_lux: 0
  daylight_lux: 100000         # full sunlight on the backdrop (README: outdoors, in sunlight)
  reflectance: 0.18            # grey-world backdrop (assumed)
# Calibrated against both recordings with one parameter set (docs/sim-to-real.md): the same LED,
# filter, spot and backdrop in both twins; only the range and the bit rate differ.
# The pooled streams carry ON and OFF events alike: the decoder uses the paper's thresholds
# (the tracked pipeline's default centres them for mostly-ON region events).
estimator:
  decoder:
    centred_thresholds: false
