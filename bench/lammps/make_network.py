#!/usr/bin/env python3
"""Writes the LAMMPS data file of the peer network (issue 5): 111 x 121 nodes,
1 mm spacing, node mass 7.3e-8 kg, nearest-neighbour bonds along x and y."""
import sys

nx, ny, l, m = 111, 121, 1e-3, 7.3e-8
out = sys.argv[1] if len(sys.argv) > 1 else "network.data"
atoms, bonds = [], []
def idx(i, j): return j * nx + i + 1
for j in range(ny):
    for i in range(nx):
        x = (i - (nx - 1) / 2) * l
        y = (j - (ny - 1) / 2) * l
        atoms.append((idx(i, j), 1, x, y, 0.0))
        if i + 1 < nx: bonds.append((idx(i, j), idx(i + 1, j)))
        if j + 1 < ny: bonds.append((idx(i, j), idx(i, j + 1)))
with open(out, "w") as f:
    f.write("peer network for laminate's benchmark\n\n")
    f.write(f"{len(atoms)} atoms\n{len(bonds)} bonds\n1 atom types\n1 bond types\n\n")
    f.write(f"{-0.06} {0.06} xlo xhi\n{-0.065} {0.065} ylo yhi\n{-0.2} {0.2} zlo zhi\n\n")
    f.write(f"Masses\n\n1 {m}\n\nAtoms # bond\n\n")
    for a in atoms: f.write(f"{a[0]} 1 {a[1]} {a[2]:.9g} {a[3]:.9g} {a[4]}\n")
    f.write("\nBonds\n\n")
    for k, (a, b) in enumerate(bonds, 1): f.write(f"{k} 1 {a} {b}\n")
