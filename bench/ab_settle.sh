#!/usr/bin/env bash
# Two (or more) builds of scaling_bench, alternated run by run on the
# published 100 m/s run to a settled residual; prints the min and median CPU
# seconds of each, and the median of its per-round ratio to the first build.
# On a host that steals time only such interleaved figures compare builds (a
# lone median moves by 30 % from one minute to the next); the paired ratio
# cancels the drift between rounds, and the order alternates from round to
# round so that neither build always runs first.
#   bash bench/ab_settle.sh RUNS BUILD_A/scaling_bench BUILD_B/scaling_bench ...
set -euo pipefail
cd "$(dirname "$0")/.."
runs=$1
shift
builds=("$@")
for r in $(seq "$runs"); do
  order=("${builds[@]}")
  if ((r % 2 == 0)); then
    order=()
    for ((i = ${#builds[@]} - 1; i >= 0; i--)); do order+=("${builds[i]}"); done
  fi
  for b in "${order[@]}"; do
    cpu=$("$b" settle examples/spectra_shield.json --velocities 100 --repeats 1 2>&1 |
      awk -F'|' '$2 ~ /100/ && $3 ~ /drag/ {gsub(/ /, "", $9); print $9}')
    echo "$r $b $cpu"
  done
done | awk -v first="${builds[0]}" '
  function median(a, n,   i, j, t) {
    for (i = 2; i <= n; i++) for (j = i; j > 1 && a[j - 1] > a[j]; j--) { t = a[j]; a[j] = a[j - 1]; a[j - 1] = t }
    return n % 2 ? a[(n + 1) / 2] : (a[n / 2] + a[n / 2 + 1]) / 2
  }
  {cpu[$2, $1] = $3; rounds[$1] = 1; seen[$2] = 1}
  END {
    for (b in seen) {
      n = 0; m = 0; mn = ""
      for (r in rounds) {
        v[++n] = cpu[b, r]
        if (mn == "" || cpu[b, r] < mn) mn = cpu[b, r]
        if (cpu[first, r] > 0) q[++m] = cpu[b, r] / cpu[first, r]
      }
      printf "%s: min %s, median %.3f CPU s (%d runs); per-round ratio to the first build: median %.3f\n", b, mn, median(v, n), n, median(q, m)
    }
  }'
