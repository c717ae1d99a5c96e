# Accuracy vs range (the paper's range figure): range 2-60 m x LED configuration.
schema: 1
sweep: range_vs_led
base: range.yaml
axes:
  - key: range_m
    values: [2, 5, 8, 12, 15, 18, 25, 40, 60]
  - name: led
    cases:
      - {name: bright_1khz, set: {led: bright, bit_rate_hz: 1000}}
      - {name: normal_1khz, set: {led: normal, bit_rate_hz: 1000}}
      - {name: normal_2.5khz, set: {led: normal, bit_rate_hz: 2500}}
      - {name: normal_5khz, set: {led: normal, bit_rate_hz: 5000}}
      - {name: normal_10khz, set: {led: normal, bit_rate_hz: 10000}}
  - key: seed
    values: [21, 22, 23]
