#!/usr/bin/env bash
# Two (or more) builds of scaling_bench, alternated run by run on the
# published 100 m/s run to a settled residual; prints the min and median CPU
# seconds of each. On a host that steals time only such interleaved figures
# compare builds (a lone median moves by 30 % from one minute to the next).
#   bash bench/ab_settle.sh RUNS BUILD_A/scaling_bench BUILD_B/scaling_bench ...
set -euo pipefail
cd "$(dirname "$0")/.."
runs=$1
shift
for _ in $(seq "$runs"); do
  for b in "$@"; do
    cpu=$("$b" settle examples/spectra_shield.json --velocities 100 --repeats 1 2>&1 |
      awk -F'|' '$2 ~ /100/ && $3 ~ /drag/ {gsub(/ /, "", $9); print $9}')
    echo "$b $cpu"
  done
done | sort -k1,1 -k2n | awk '
  {v[$1] = v[$1] " " $2; n[$1]++}
  END {for (b in v) {k = split(v[b], x, " "); printf "%s: min %s, median %s CPU s (%d runs)\n", b, x[1], x[int((k + 1) / 2)], k}}'
