#!/usr/bin/env python3
"""Compares laminate's history (solver_bench --history) with LAMMPS' thermo
output (indent.in / free_sphere.in), at LAMMPS' output steps.

  compare_histories.py OURS.csv LAMMPS.stdout [label]

Prints the centre deflection and (free sphere) the sphere velocity at a few
times, and the largest differences: deflection relative to LAMMPS' value
(from 20 us on: earlier the deflection is a few node spacings' worth of
micrometres), velocity relative to the impact velocity and to LAMMPS' change
of velocity.  laminate's velocity is a half-step value (t - dt/2).
"""
import bisect
import csv
import sys

ours_path, lmp_path = sys.argv[1], sys.argv[2]
label = sys.argv[3] if len(sys.argv) > 3 else ""
dt = 2e-8

rows = list(csv.DictReader(open(ours_path)))
ot = [float(r["time_s"]) for r in rows]
od = [float(r["centre_deflection_m"]) for r in rows]
ov = [float(r["projectile_velocity_m_s"]) for r in rows]


def interp(ts, vs, t):
    k = bisect.bisect_left(ts, t)
    if k <= 0:
        return vs[0]
    if k >= len(ts):
        return vs[-1]
    a, b = ts[k - 1], ts[k]
    return vs[k - 1] + (vs[k] - vs[k - 1]) * (t - a) / (b - a)


lines = open(lmp_path).read().splitlines()
start = next(i for i, l in enumerate(lines) if l.split()[:2] == ["Step", "v_t"])
head = lines[start].split()
lmp = []
for l in lines[start + 1:]:
    if l.startswith("Loop time"):
        break
    lmp.append(dict(zip(head, map(float, l.split()))))
free = "v_vb" in head
ovt = [t - dt / 2 for t in ot]  # half-step velocities
worst_d = worst_v = 0.0
v0 = 100.0
dv_lmp = v0 - lmp[-1]["v_vb"] if free else 0.0
print(f"{label}: t_us  defl_lammps_mm  defl_ours_mm  diff%" + ("  v_lammps  v_ours  diff_m_s" if free else ""))
for k, r in enumerate(lmp):
    t = r["v_t"]
    d_o = interp(ot, od, t)
    d_l = r["v_defl"]
    if t >= 20e-6:
        worst_d = max(worst_d, abs(d_o - d_l) / d_l)
    line = f"  {t*1e6:6.1f}  {d_l*1e3:10.4f}  {d_o*1e3:10.4f}  {100*(d_o-d_l)/max(d_l,1e-12):+7.3f}"
    if free:
        v_o = interp(ovt, ov, t)
        worst_v = max(worst_v, abs(v_o - r["v_vb"]))
        line += f"  {r['v_vb']:9.4f}  {v_o:9.4f}  {v_o - r['v_vb']:+8.4f}"
    if k % 15 == 0 or k == len(lmp) - 1:
        print(line)
print(f"{label}: largest centre-deflection difference from 20 us on: {100*worst_d:.3f} % of LAMMPS' deflection")
if free:
    print(f"{label}: largest sphere-velocity difference: {worst_v:.4f} m/s = {100*worst_v/v0:.3f} % of the "
          f"impact velocity, {100*worst_v/dv_lmp:.2f} % of LAMMPS' velocity change ({dv_lmp:.3f} m/s)")
