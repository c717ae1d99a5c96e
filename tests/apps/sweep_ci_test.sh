#!/usr/bin/env bash
# The CI sweep with accuracy floors: scenarios/ci_sweep.yaml (2 speeds × 2 bit rates on a small
# sensor, seconds in all) through every stage — emulator, spatial filter, GA-UKF, decoder, scoring —
# fails the build when a score falls below its floor, so a regression anywhere shows up here.
# The floors sit a few points under what the receivers reach today (docs/results.md).
#   sweep_ci_test.sh EVLINK SOURCE_DIR
set -eu
evlink=$1
src=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$evlink" sweep "$src/scenarios/ci_sweep.yaml" -q -o "$tmp/ci" --jobs 2 --tracker gaukf,oracle --no-report \
  --floor "oracle:character_accuracy=0.95" \
  --floor "gaukf:character_accuracy=0.95" \
  --floor "gaukf:word_accuracy=0.90" \
  --floor "gaukf:tracked_fraction=0.95" \
  --floor "gaukf:centre_rmse_px=2.5"
