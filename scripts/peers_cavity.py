"""σ of a PySPH lid-driven cavity run (pysph.examples.cavity) against Ghia et al. (1982),
measured as `wcsph validate` measures its own cavities (host/src/studies/validate/mod.rs,
`cavity_ghia_rows`).

    $PEERS_VENV/bin/python scripts/peers_cavity.py OUTPUT_DIR [REFERENCE_DIR]

OUTPUT_DIR is the run's directory: its post-processing writes `results.npz` with the
centreline profiles u(y) on x = 0.5 and v(x) on y = 0.5, on 101 points, interpolated from the
particles and averaged over the last outputs (the example's own post-processing).
REFERENCE_DIR defaults to ../shared/reference beside the repository (or $WCSPH_REFERENCE); it
holds ghia1982_re100_u.csv and ghia1982_re100_v.csv. σ is the RMS of the difference at Ghia's
interior points (0 < y < 1, at the grid coordinate of his table), the profile interpolated
linearly; the script prints `sigma_u sigma_v`.
"""

import csv
import math
import os
import sys

import numpy as np


def ghia(path):
    pts = []
    with open(path) as f:
        for row in csv.reader(f):
            try:
                pos, val = float(row[2]), float(row[3])
            except (ValueError, IndexError):
                continue
            if 0.0 < pos < 1.0:
                pts.append((pos, val))
    return sorted(pts)


def sigma(x, prof, ref):
    d = [np.interp(p, x, prof) - v for p, v in ref]
    return math.sqrt(sum(e * e for e in d) / len(d))


def main():
    out = sys.argv[1]
    here = os.path.dirname(os.path.abspath(__file__))
    ref = sys.argv[2] if len(sys.argv) > 2 else os.environ.get(
        "WCSPH_REFERENCE", os.path.join(here, "..", "..", "shared", "reference"))
    r = np.load(os.path.join(out, "results.npz"))
    x = r["x"]
    su = sigma(x, r["u_c"], ghia(os.path.join(ref, "ghia1982_re100_u.csv")))
    sv = sigma(x, r["v_c"], ghia(os.path.join(ref, "ghia1982_re100_v.csv")))
    print(f"{su:.4f} {sv:.4f}")


if __name__ == "__main__":
    main()
