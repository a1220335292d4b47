#!/usr/bin/env bash
# Output comparison of two millsound binaries ("behaviour bitwise unchanged" for a refactoring, issue 13): the same
# small runs with each, every output file compared byte for byte, a JSON file that differs compared again without
# the keys that measure the machine (wall times, rates, memory per ball, thread count; bench/arch_compare.py).
# Each binary runs in the same directory (OUT/work, then moved to OUT/old or OUT/new), so absolute paths written
# into the outputs are the same.
#   run     drum/scenes/sweeps/tiny_drum.toml (fixed short times, lifters, a lab sensor), 2 threads
#   run     drum/scenes/quick.toml cut short (--set time.steady=fixed ... : 0.05 s settle, turn, record)
#   run     drum/scenes/plate_impact.toml (the single-contact summary and its AE)
#   synth   the tiny run's impacts.csv with its scene
#   sweep   tiny_drum.toml, FL 0.5 x {45, 60} rpm (the chain protocol), then report --no-plots
# Usage: bench/arch_compare.sh OLD_BINARY NEW_BINARY [OUT]   (about a minute on 2 idle cores; exit 1 on a difference)
set -euo pipefail
old=$(realpath "${1:?usage: arch_compare.sh OLD_BINARY NEW_BINARY [OUT]}")
new=$(realpath "${2:?usage: arch_compare.sh OLD_BINARY NEW_BINARY [OUT]}")
out=$(realpath -m "${3:-out/arch_compare}")
src=$(cd "$(dirname "$0")/.." && pwd)
scenes="$src/drum/scenes"
rm -rf "$out"
mkdir -p "$out"
short=(--set time.steady=fixed --set time.steady_s=0.05 --set time.settle_s=0.05 --set time.record_s=0.05)

outputs_of() {  # outputs_of BINARY: every run into $out/work
  local bin=$1 w="$out/work"
  mkdir -p "$w"
  "$bin" run "$scenes/sweeps/tiny_drum.toml" --out "$w/tiny" --threads 2 --quiet
  "$bin" run "$scenes/quick.toml" --out "$w/quick" --threads 2 --quiet "${short[@]}"
  "$bin" run "$scenes/plate_impact.toml" --out "$w/plate" --threads 1 --quiet
  "$bin" synth "$w/tiny/impacts.csv" --scene "$scenes/sweeps/tiny_drum.toml" --out "$w/synth" --quiet
  cat > "$w/two.toml" <<EOF
scene = "$scenes/sweeps/tiny_drum.toml"
name = "two"
[grid]
"drum.fill_level" = [0.5]
"drum.rpm" = [45.0, 60.0]
[report]
peaks = [1]
EOF
  "$bin" sweep "$w/two.toml" --out "$w/sweep" --jobs 1 --threads 2 --quiet
  "$bin" report "$w/sweep" --no-plots > "$w/report.stdout"
}

for side in old new; do
  bin=$old
  [ "$side" = new ] && bin=$new
  start=$(date +%s)
  outputs_of "$bin"
  mv "$out/work" "$out/$side"
  echo "$side: $bin, $(( $(date +%s) - start )) s"
done
python3 "$src/bench/arch_compare.py" "$out/old" "$out/new"
