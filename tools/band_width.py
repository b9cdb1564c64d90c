#!/usr/bin/env python3
"""The band's width across its path in a run's snapshot: the full width at half maximum, in y,
of a particle field (default the effective plastic strain) over the particles (at their current
positions) within half the spacing --h of a vertical line x = X, its excess over the profile's ends.

    python3 tools/band_width.py RUN_DIR --time 30 --x 51.5 [--field eff_plastic_strain]
        --h 0.25 [--window 5]

Prints the time of the snapshot nearest --time (µs), the number of particles on the line, the
peak and the width (mm). Reads the run's ASCII .vtu snapshots (snapshots.pvd).
"""
import argparse
import re
import sys
import xml.etree.ElementTree as ET
from pathlib import Path


def read_vtu(path, field):
    root = ET.parse(path).getroot()
    piece = root.find(".//Piece")
    pts = piece.find("Points/DataArray").text.split()
    xyz = [tuple(float(v) for v in pts[i:i + 3]) for i in range(0, len(pts), 3)]
    data = None
    for a in piece.find("PointData"):
        if a.get("Name") == field:
            data = [float(v) for v in a.text.split()]
    if data is None:
        sys.exit(f"{path}: no field {field}")
    return xyz, data


def fwhm(ys, vs):
    """FWHM of the excess of vs (sorted by ys) over the mean of its two end values."""
    n = len(vs)
    if n < 3:
        return 0.0, 0.0
    base = 0.5 * (vs[0] + vs[-1])
    e = [v - base for v in vs]
    i = max(range(n), key=lambda k: e[k])
    half = 0.5 * e[i]
    if half <= 0:
        return 0.0, 0.0
    lo, hi = ys[0], ys[-1]
    for k in range(i, 0, -1):
        if e[k - 1] < half:
            lo = ys[k - 1] + (half - e[k - 1]) / (e[k] - e[k - 1]) * (ys[k] - ys[k - 1])
            break
    for k in range(i, n - 1):
        if e[k + 1] < half:
            hi = ys[k] + (e[k] - half) / (e[k] - e[k + 1]) * (ys[k + 1] - ys[k])
            break
    return hi - lo, e[i]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("run")
    ap.add_argument("--time", type=float, required=True, help="µs")
    ap.add_argument("--x", type=float, required=True, help="mm")
    ap.add_argument("--field", default="eff_plastic_strain")
    ap.add_argument("--window", type=float, default=5.0, help="half-height of the profile (mm) about the peak")
    ap.add_argument("--h", type=float, required=True, help="the particle spacing there (mm)")
    a = ap.parse_args()
    d = Path(a.run)
    pvd = (d / "snapshots.pvd").read_text()
    sets = [(float(t), f) for t, f in re.findall(r'timestep="([0-9.eE+-]+)"[^>]*file="([^"]+)"', pvd)]
    t, f = min(sets, key=lambda s: abs(s[0] - a.time))
    xyz, data = read_vtu(d / f, a.field)
    x0 = a.x * 1e-3
    h = a.h * 1e-3
    line = sorted((p[1], v) for p, v in zip(xyz, data) if abs(p[0] - x0) <= 0.5 * h + 1e-9)
    if not line:
        sys.exit("no particle on the line")
    peak_y = max(line, key=lambda s: s[1])[0]
    w = a.window * 1e-3
    line = [s for s in line if abs(s[0] - peak_y) <= w]
    ys = [s[0] for s in line]
    vs = [s[1] for s in line]
    width, peak = fwhm(ys, vs)
    print(f"t {t:.2f} us  x {a.x} mm  h {h*1e3:.4f} mm  particles {len(line)}  peak {a.field} {peak:.4g} at y {peak_y*1e3:.3f} mm  FWHM {width*1e3:.3f} mm")


if __name__ == "__main__":
    main()
