#!/usr/bin/env python3
"""The band's path of finished runs: the tracked tip's height y where it first passes each x.

    python3 tools/band_path.py [LABEL=]RUN_DIR... [--x 55,60,70,80,90,99] [--svg paths.svg]

Reads each run's history.csv (`tip_x_mm`, `tip_y_mm` while `band_length_mm` > 0), keeps each
new largest x, and prints y at the given x (linear between samples; '-' where the band did
not get that far) as a Markdown table, with the time it got there. With --svg, draws the
paths (y against x) on one chart, the notch line dashed.
"""

import argparse
import csv
import os
import sys


def path(run):
    """(x, y, t) of the tip each time it reaches a new largest x."""
    pts = []
    with open(os.path.join(run, "history.csv")) as f:
        for r in csv.DictReader(f):
            if float(r["band_length_mm"]) <= 0.0:
                continue
            x, y, t = float(r["tip_x_mm"]), float(r["tip_y_mm"]), float(r["time_us"])
            if not pts or x > pts[-1][0]:
                pts.append((x, y, t))
    return pts


def at(pts, x):
    """(y, t) where the path first reaches x, or None."""
    for (x0, y0, t0), (x1, y1, t1) in zip(pts, pts[1:]):
        if x1 >= x >= x0:
            s = (x - x0) / (x1 - x0)
            return y0 + s * (y1 - y0), t0 + s * (t1 - t0)
    return None


COLOURS = ["#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2",
           "#7f7f7f", "#bcbd22", "#17becf"]


def svg(paths, out, notch_y=50.0):
    w, h, m = 640, 400, 50
    xs = [p[0] for _, pts in paths for p in pts] + [50.0, 100.0]
    ys = [p[1] for _, pts in paths for p in pts] + [notch_y - 5, notch_y + 5]
    x0, x1, y0, y1 = 50.0, max(100.0, max(xs)), min(ys) - 1, max(ys) + 1
    sx = lambda x: m + (x - x0) / (x1 - x0) * (w - 2 * m)
    sy = lambda y: h - m - (y - y0) / (y1 - y0) * (h - 2 * m)
    o = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" '
         f'font-family="sans-serif" font-size="11">',
         f'<rect width="{w}" height="{h}" fill="white"/>',
         f'<line x1="{sx(x0)}" y1="{sy(notch_y)}" x2="{sx(x1)}" y2="{sy(notch_y)}" '
         'stroke="#999" stroke-dasharray="4 3"/>',
         f'<text x="{sx(x1) - 4}" y="{sy(notch_y) - 4}" text-anchor="end" fill="#666">'
         'notch line</text>']
    for v in range(int(x0), int(x1) + 1, 10):
        o.append(f'<text x="{sx(v)}" y="{h - m + 16}" text-anchor="middle">{v}</text>')
    yv = int(y0)
    while yv <= y1:
        o.append(f'<text x="{m - 6}" y="{sy(yv) + 4}" text-anchor="end">{yv}</text>')
        yv += 2
    o.append(f'<rect x="{m}" y="{m}" width="{w - 2 * m}" height="{h - 2 * m}" fill="none" '
             'stroke="#333"/>')
    o.append(f'<text x="{w / 2}" y="{h - 12}" text-anchor="middle">x (mm): notch tip at 50, '
             'far edge at 100</text>')
    o.append(f'<text x="14" y="{h / 2}" transform="rotate(-90 14 {h / 2})" '
             'text-anchor="middle">band tip y (mm); impact below the notch line</text>')
    for k, (name, pts) in enumerate(paths):
        c = COLOURS[k % len(COLOURS)]
        d = " ".join(f"{sx(x):.1f},{sy(y):.1f}" for x, y, _ in pts)
        o.append(f'<polyline points="{d}" fill="none" stroke="{c}" stroke-width="1.5"/>')
        o.append(f'<text x="{m + 8}" y="{m + 14 + 13 * k}" fill="{c}">{name}</text>')
    o.append("</svg>")
    with open(out, "w") as f:
        f.write("\n".join(o) + "\n")


def main():
    a = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    a.add_argument("runs", nargs="+")
    a.add_argument("--x", default="55,60,65,70,80,90,99")
    a.add_argument("--svg")
    o = a.parse_args()
    xs = [float(v) for v in o.x.split(",")]
    paths = []
    print("| run | " + " | ".join(f"x = {x:g}" for x in xs) + " |")
    print("|---" * (len(xs) + 1) + "|")
    for arg in o.runs:
        label, _, run = arg.rpartition("=")
        try:
            pts = path(run)
        except (OSError, KeyError) as e:
            print(f"{run}: {e}", file=sys.stderr)
            return 1
        paths.append((label or os.path.basename(os.path.normpath(run)), pts))
        cells = []
        for x in xs:
            v = at(pts, x)
            cells.append("-" if v is None else f"{v[0]:.2f} ({v[1]:.0f} µs)")
        print(f"| {paths[-1][0]} | " + " | ".join(cells) + " |")
    if o.svg:
        svg(paths, o.svg)
    return 0


if __name__ == "__main__":
    sys.exit(main())
