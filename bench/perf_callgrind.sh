#!/usr/bin/env bash
# Instruction counts (valgrind's callgrind): repeatable on a loaded machine,
# so before/after comparisons of a change are made with these.
#   bash bench/perf_callgrind.sh
# 1. solver_bench elastic sheet and laminate, 1 000 steps: instructions per
#    node-step (whole program incl. set-up) and their ratio;
# 2. where the laminate's instructions go (functions, inclusive share);
# 3. the sphere contact's instructions per step on the published scene and
#    on a target 2 x 2 larger (4 x the nodes), 400 steps each;
# 4. the published scene at 100 m/s with its default output and without
#    (scaling_bench output): the instructions the output costs.
set -euo pipefail
cd "$(dirname "$0")/.."
command -v valgrind > /dev/null || { echo "perf_callgrind: no valgrind" >&2; exit 2; }
b=build/bench
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
total() { callgrind_annotate "$1" 2>/dev/null | awk '/PROGRAM TOTALS/ {gsub(",", "", $1); print $1}'; }
fn() {  # inclusive instructions of functions matching $2
  callgrind_annotate --inclusive=yes --threshold=100 "$1" 2>/dev/null |
    awk -v pat="$2" 'index($0, pat) {gsub(",", "", $1); s += $1} END {print s + 0}'
}

declare -A ips
for s in elastic laminate; do
  valgrind --tool=callgrind --callgrind-out-file="$work/$s.out" \
    $b/solver_bench --only $s --repeats 1 --steps 1000 > "$work/$s.txt" 2> /dev/null
  nodes=$(awk -v s=$s '$1 == s {print $2}' "$work/$s.txt")
  t=$(total "$work/$s.out")
  ips[$s]=$(python3 -c "print(f'{$t / ($nodes * 1000):.1f}')")
  echo "$s: $t instructions, $nodes nodes x 1000 steps: ${ips[$s]} per node-step"
done
python3 -c "print(f'laminate / elastic_sheet instructions per node-step: {${ips[laminate]} / ${ips[elastic]}:.2f}')"

echo
short() {  # function names without paths, namespaces and argument lists
  sed -e 's/ \[[^]]*\]$//' -e 's/???://' -e 's/laminate::solver::internal:://g' \
      -e 's/(anonymous namespace):://g' -e 's/(laminate::solver::internal::(anonymous namespace)::Kind)//g' \
      -e 's/>(.*/>/' -e 's/::\([A-Za-z]*\)(.*/::\1/'
}
for s in laminate elastic; do
  echo "$s, functions by own (exclusive) share of the program total:"
  callgrind_annotate --threshold=100 "$work/$s.out" 2>/dev/null |
    awk '/PROGRAM TOTALS/ {gsub(",", "", $1); tot = $1; next}
         tot && /^ *[0-9,]+ +\( *[0-9.]+%\)/ && shown < 8 {
           n = $1; gsub(",", "", n); line = $0; sub(/^ *[0-9,]+ +\( *[0-9.]+%\) +/, "", line)
           printf "  %5.1f %%  %s\n", 100 * n / tot, line; ++shown }' | short
done

echo
echo "sphere contact instructions per step against target size (published scene, 400 steps):"
for scale in 1 2; do
  valgrind --tool=callgrind --callgrind-out-file="$work/c$scale.out" \
    $b/scaling_bench contact examples/spectra_shield.json --scale $scale --steps 400 > "$work/c$scale.txt" 2> /dev/null
  nodes=$(sed -n 's/.*target x [0-9.]*, \([0-9]*\) nodes.*/\1/p' "$work/c$scale.txt")
  steps=$(sed -n 's/.*nodes, \([0-9]*\) steps.*/\1/p' "$work/c$scale.txt")
  sphere=$(fn "$work/c$scale.out" "SphereContact::")
  tot=$(total "$work/c$scale.out")
  python3 -c "print(f'  target x{$scale}: {$nodes} nodes, {$steps} steps: sphere contact {$sphere / $steps:.0f} instructions per step; whole program {$tot / ($nodes * $steps):.1f} per node-step')"
done

echo
echo "output cost, published scene at 100 m/s to its stop rule:"
for v in with without; do
  valgrind --tool=callgrind --callgrind-out-file="$work/o_$v.out" \
    $b/scaling_bench output examples/spectra_shield.json --variant $v > "$work/o_$v.txt" 2> /dev/null
  declare "out_$v=$(total "$work/o_$v.out")"
  echo "  $(grep -h steps "$work/o_$v.txt"): $(total "$work/o_$v.out") instructions"
done
python3 -c "print(f'  output: {100 * ($out_with - $out_without) / $out_without:.2f} % of the instructions of the run without')"
