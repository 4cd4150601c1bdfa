#!/usr/bin/env bash
# The peer, side by side (performance issue): the same square network in
# LAMMPS and in laminate, one thread each, node-steps per second as medians
# of several runs, and their ratio. Needs Debian's lammps (apt-get install
# lammps) and a built tree (build/bench/solver_bench).
#   bash bench/peer_lammps.sh [REPEATS]
set -euo pipefail
cd "$(dirname "$0")/.."
repeats=${1:-5}
command -v lmp >/dev/null || { echo "peer_lammps: no lmp (apt-get install lammps)" >&2; exit 2; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
python3 bench/lammps/make_network.py "$work/network.data"
cp bench/lammps/indent.in "$work/"
lammps=()
for _ in $(seq "$repeats"); do
  t=$(cd "$work" && OMP_NUM_THREADS=1 lmp -in indent.in -log none 2>&1 | sed -n 's/^Loop time of \([0-9.e+-]*\) on 1 procs for 7500 steps with 13431 atoms.*/\1/p')
  lammps+=("$t")
done
median() { printf '%s\n' "$@" | sort -g | awk '{a[NR]=$1} END{print a[int((NR+1)/2)]}'; }
t_lmp=$(median "${lammps[@]}")
ours=$(build/bench/solver_bench --only elastic --repeats "$repeats" | awk '/^elastic/ {print $4}')
python3 - "$t_lmp" "$ours" <<'PY'
import sys
t_lmp, ns_ours = float(sys.argv[1]), float(sys.argv[2])
node_steps = 13431 * 7500
lmp = node_steps / t_lmp
us = 1e9 / ns_ours
print(f"LAMMPS  : loop {t_lmp:.3f} s, {lmp:.3g} node-steps/s ({1e9/lmp:.1f} ns per node-step)")
print(f"laminate: {us:.3g} node-steps/s ({ns_ours:.2f} ns per node-step)")
print(f"ratio laminate / LAMMPS: {us/lmp:.2f}")
PY
