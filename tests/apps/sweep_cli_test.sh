#!/usr/bin/env bash
# evlink run / sweep / merge from the command line: a sweep run as three shards in parallel
# processes merges to exactly the single-process result; a killed sweep resumes and does only
# what is missing; floors fail the command; bad input is one line and exit 1.
#   sweep_cli_test.sh EVLINK SOURCE_DIR
set -u
evlink=$1
src=$2
sweep=$src/scenarios/ci_sweep.yaml
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0
check() {  # check NAME EXPECTED_RC CMD...
  local name=$1 want=$2
  shift 2
  "$@" > "$tmp/out" 2> "$tmp/err"
  local rc=$?
  if [ "$rc" -ne "$want" ]; then
    echo "FAIL $name: exit $rc, expected $want"; cat "$tmp/out" "$tmp/err"; fail=1; return
  fi
  echo "ok   $name"
}
rows() { echo $(( $(wc -l < "$1") - 1 )); }

check "one run, json" 0 "$evlink" run "$src/scenarios/ci_moving.yaml" -q --tracker gaukf,oracle --json -o "$tmp/run"
grep -q '"tracker":"oracle"' "$tmp/out" || { echo "FAIL run --json lacks the oracle"; fail=1; }
[ -f "$tmp/run/result.json" ] && [ "$(rows "$tmp/run/results.csv")" -eq 2 ] || { echo "FAIL run files"; fail=1; }

check "single-process sweep" 0 "$evlink" sweep "$sweep" -q -o "$tmp/single" --jobs 2 --tracker gaukf,oracle
[ "$(rows "$tmp/single/results.csv")" -eq 8 ] || { echo "FAIL expected 8 rows"; fail=1; }
for f in summary.md index.html; do [ -s "$tmp/single/$f" ] || { echo "FAIL no $f"; fail=1; }; done
ls "$tmp/single/plots/"*.png > /dev/null 2>&1 || { echo "FAIL no plots"; fail=1; }

# Three shards at once, in separate processes, then merged.
pids=()
for i in 0 1 2; do
  "$evlink" sweep "$sweep" -q -o "$tmp/shard$i" --shard "$i/3" --tracker gaukf,oracle > "$tmp/shard$i.log" 2>&1 &
  pids+=($!)
done
for p in "${pids[@]}"; do wait "$p" || { echo "FAIL a shard process failed"; cat "$tmp"/shard*.log; fail=1; }; done
check "merge shards" 0 "$evlink" merge "$tmp/shard0" "$tmp/shard1" "$tmp/shard2" -o "$tmp/merged"
[ "$(rows "$tmp/merged/results.csv")" -eq 8 ] || { echo "FAIL merged rows"; fail=1; }
# merge refuses two rows of one run whose outcomes differ, so this is the equality check.
check "shards equal the single process" 0 "$evlink" merge "$tmp/single" "$tmp/merged" -o "$tmp/both"
[ "$(rows "$tmp/both/results.csv")" -eq 8 ] || { echo "FAIL both rows"; fail=1; }

# Kill simulation: the header, one complete run (2 rows) and half a line; resume.
head -n 3 "$tmp/single/results.csv" > "$tmp/cut.csv"
printf '"ci/speed' >> "$tmp/cut.csv"
mkdir -p "$tmp/resumed" && mv "$tmp/cut.csv" "$tmp/resumed/results.csv"
check "resume after a kill" 0 "$evlink" sweep "$sweep" -q -o "$tmp/resumed" --tracker gaukf,oracle
grep -q "ran 3, skipped 1" "$tmp/out" || { echo "FAIL resume did not skip the done run:"; cat "$tmp/out"; fail=1; }
check "resumed equals single" 0 "$evlink" merge "$tmp/single" "$tmp/resumed" -o "$tmp/both2"
[ "$(rows "$tmp/both2/results.csv")" -eq 8 ] || { echo "FAIL resumed rows"; fail=1; }
check "nothing left to do" 0 "$evlink" sweep "$sweep" -q -o "$tmp/resumed" --tracker gaukf,oracle --no-report
grep -q "ran 0, skipped 4" "$tmp/out" || { echo "FAIL second resume ran something"; fail=1; }

check "an unreachable floor fails" 1 "$evlink" sweep "$sweep" -q -o "$tmp/resumed" --tracker gaukf,oracle \
      --no-report --floor oracle:word_accuracy=1.5
grep -q "floor violated" "$tmp/err" || { echo "FAIL no violation listed"; fail=1; }
check "a malformed floor" 1 "$evlink" sweep "$sweep" -q -o "$tmp/x" --floor word_accuracy
check "an unknown tracker" 1 "$evlink" run "$src/scenarios/ci_moving.yaml" -q --tracker kalman -o "$tmp/x"
[ "$(wc -l < "$tmp/err")" -eq 1 ] || { echo "FAIL error is not one line"; cat "$tmp/err"; fail=1; }
check "a bad override" 1 "$evlink" run "$src/scenarios/ci_moving.yaml" -q --set motion.speed_px_s=fast -o "$tmp/x"
check "a bad shard" 1 "$evlink" sweep "$sweep" -q -o "$tmp/x" --shard 3/3
check "report rewrites" 0 "$evlink" report "$tmp/both"

# Video input: frames rendered from a scenario, then emulated.
mkdir -p "$tmp/frames"
for i in 0 1 2 3; do
  "$evlink" render "$src/scenarios/ci_moving.yaml" --at $((i * 1000)) -o "$tmp/frames/f$i.png" > /dev/null || fail=1
done
check "emulate a frame directory" 0 "$evlink" emulate --frames "$tmp/frames" --fps 1000 -o "$tmp/video.raw" -q
check "its events are an EVT3 file" 0 "$evlink" info --json "$tmp/video.raw"
grep -q '"width":320' "$tmp/out" || { echo "FAIL emulated geometry"; cat "$tmp/out"; fail=1; }
check "frames need a rate" 1 "$evlink" emulate --frames "$tmp/frames" -o "$tmp/nofps.raw" -q
[ ! -e "$tmp/nofps.raw" ] && [ ! -e "$tmp/nofps.raw.partial" ] || { echo "FAIL partial output left behind"; fail=1; }
# Looking at a run: one PNG per 4 ms packet of the span.
check "view frames" 0 "$evlink" view "$src/scenarios/ci_moving.yaml" -o "$tmp/view" --to-ms 40 --crop 96 --scale 2
[ "$(ls "$tmp/view"/frame_*.png 2>/dev/null | wc -l)" -eq 10 ] || { echo "FAIL expected 10 view frames"; ls "$tmp/view"; fail=1; }
check "view rejects a bad span" 1 "$evlink" view "$src/scenarios/ci_moving.yaml" -o "$tmp/view2" --from-ms 30 --to-ms 10
check "a missing video" 1 "$evlink" emulate --video "$tmp/none.mp4" -o "$tmp/v.raw" -q
exit $fail
