#!/usr/bin/env python3
"""Centreline errors of a cavity run against a grid reference, two ways (SPEC §6).

usage: centreline_particles.py RUN_DIR REF_DIR [L U DX]

RUN_DIR: a `wcsph run` output (line_vertical.csv, line_horizontal.csv, particles_final.csv);
REF_DIR: a `wcsph reference cavity` output (its two centreline CSVs). Defaults: the paper's
cavity, L = U = 1e-3, dx = 2.5e-5.

Prints sigma of u on x = L/2 and of v on y = L/2, velocities / U:
- probe: the run's Shepard-interpolated probe lines at their interior points;
- particles: the fluid particles within dx/2 of each centreline at the last step (their stored
  half-step velocities) against the reference, interpolated linearly at each particle.
"""
import csv
import math
import sys

run, ref = sys.argv[1], sys.argv[2]
L, U, DX = (float(v) for v in sys.argv[3:6]) if len(sys.argv) > 5 else (1e-3, 1e-3, 2.5e-5)


def load(path):
    return [(float(r["s"]), float(r["vx"]), float(r["vy"])) for r in csv.DictReader(open(path))]


def interp(table, s, col):
    for a, b in zip(table, table[1:]):
        if a[0] <= s <= b[0]:
            t = (s - a[0]) / (b[0] - a[0]) if b[0] > a[0] else 0.0
            return a[col] + (b[col] - a[col]) * t
    return table[-1][col]


def rms(errors):
    return math.sqrt(sum(e * e for e in errors) / len(errors)) if errors else float("nan")


ref_v = load(ref + "/line_vertical.csv")
ref_h = load(ref + "/line_horizontal.csv")


def probe(name, col, table):
    pts = load(run + "/line_%s.csv" % name)
    return rms([(q[col] - interp(table, q[0], col)) / U for q in pts if 0 < q[0] < L * (1 - 1e-9)])


fluid = [r for r in csv.DictReader(open(run + "/particles_final.csv")) if r["kind"] == "fluid"]
ev, eh = [], []
for r in fluid:
    x, y = float(r["x"]), float(r["y"])
    if abs(x - L / 2) < DX / 2 and 0 < y < L:
        ev.append((float(r["vx"]) - interp(ref_v, y, 1)) / U)
    if abs(y - L / 2) < DX / 2 and 0 < x < L:
        eh.append((float(r["vy"]) - interp(ref_h, x, 2)) / U)

print("probe     sigma(v_x) vertical %.4f  sigma(v_y) horizontal %.4f" % (
    probe("vertical", 1, ref_v), probe("horizontal", 2, ref_h)))
print("particles sigma(v_x) vertical %.4f  sigma(v_y) horizontal %.4f  (%d and %d particles)" % (
    rms(ev), rms(eh), len(ev), len(eh)))
