"""Surge front of a PySPH dam_break_2d run against Martin & Moyce (1952), measured as
`wcsph dambreak` measures its own (host/src/studies/dambreak.rs, `measure` and `errors`).

    PYTHONPATH= $PEERS_VENV/bin/python scripts/peers_front.py OUTPUT_DIR [REFERENCE_CSV]

OUTPUT_DIR holds the run's `dam_break_2d_*.npz` (or .hdf5) files; REFERENCE_CSV defaults to
../shared/reference/martin_moyce1952_n2_2_surge_front.csv (columns T, Z). The definitions are
those of wcsph: a, the fluid column width, is the extent of the first frame's fluid centres plus
dx; the left wall and the floor are at the lowest fluid centres less dx/2; g = 9.81. dx is the
first frame's lattice spacing (the smallest gap between distinct x of the fluid), not
sqrt(m/rho) as in wcsph: PySPH's example sets m from its default spacing 0.03 m whatever --dx. The front z is the largest x, from the left wall, among
*connected* fluid particles (at least 3 other fluid particles within 2 dx) in the floor region
(y - floor < a/2), plus dx/2; Z = z/a against T = t sqrt(2g/a). The history is interpolated
linearly at each reference T <= 2.5 and the largest, RMS and mean relative errors printed.
"""

import glob
import math
import os
import sys

import numpy as np
from pysph.solver.utils import load

MIN_NEIGHBOURS = 3
NEIGHBOUR_RADIUS = 2.0
T_TARGET = 2.5
G = 9.81


def connected_front(x, y, dx, x_wall, y_floor, a):
    rad = NEIGHBOUR_RADIUS * dx
    floor = (y - y_floor) < 0.5 * a
    order = np.argsort(-x)
    for i in order:
        if not floor[i]:
            continue
        d2 = (x - x[i]) ** 2 + (y - y[i]) ** 2
        # the particle itself is at distance 0: not counted
        if np.count_nonzero(d2 < rad * rad) - 1 >= MIN_NEIGHBOURS:
            return (x[i] - x_wall + 0.5 * dx) / a
    return float("nan")


def main():
    out = sys.argv[1]
    here = os.path.dirname(os.path.abspath(__file__))
    ref_path = sys.argv[2] if len(sys.argv) > 2 else os.path.join(
        here, "..", "..", "shared", "reference", "martin_moyce1952_n2_2_surge_front.csv")
    files = sorted(glob.glob(os.path.join(out, "*_[0-9]*.npz")) +
                   glob.glob(os.path.join(out, "*_[0-9]*.hdf5")),
                   key=lambda f: int(os.path.splitext(f)[0].rsplit("_", 1)[1]))
    if not files:
        sys.exit(f"peers_front: no output files in {out}")
    hist = []
    geo = None
    for f in files:
        data = load(f)
        fl = data["arrays"]["fluid"]
        t = float(data["solver_data"]["t"])
        x, y = np.asarray(fl.x, float), np.asarray(fl.y, float)
        if geo is None:
            xs = np.unique(np.round(x, 9))
            dx = float(np.diff(xs).min())
            a = x.max() - x.min() + dx
            geo = (dx, x.min() - 0.5 * dx, y.min() - 0.5 * dx, a)
        dx, x_wall, y_floor, a = geo
        ok = np.isfinite(x) & np.isfinite(y)
        z = connected_front(x[ok], y[ok], dx, x_wall, y_floor, a)
        hist.append((t * math.sqrt(2.0 * G / a), z))
    ref = np.loadtxt(ref_path, delimiter=",", skiprows=1)
    ts = np.array([h[0] for h in hist])
    zs = np.array([h[1] for h in hist])
    errs = []
    for big_t, z_ref in ref:
        if 0.0 < big_t <= T_TARGET + 1e-9 and ts[0] <= big_t <= ts[-1]:
            errs.append((np.interp(big_t, ts, zs) - z_ref) / z_ref)
    errs = np.array(errs)
    dx, _, _, a = geo
    print(f"frames {len(hist)}, dx {dx:.4g} m, a {a:.4g} m, T up to {ts[-1]:.3f}")
    if len(errs) == 0:
        sys.exit("peers_front: the run does not reach the reference times")
    print(f"Martin & Moyce front, T <= {T_TARGET}: {len(errs)} points, "
          f"max rel {100 * np.abs(errs).max():.1f} %, "
          f"rms rel {100 * math.sqrt(np.mean(errs ** 2)):.1f} %, mean {100 * errs.mean():+.1f} %")


if __name__ == "__main__":
    main()
