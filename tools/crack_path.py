#!/usr/bin/env python3
"""The cleavage crack that starts at an arrested band tip: where it goes and how fast.

    python3 tools/crack_path.py RUN [--link MM] [--band-tip X,Y]

RUN is a run directory (events.csv and summary.json). Starting from the crack that decided
the outcome (summary.json `deciding_crack_at_mm`, or the first cleavage event within 3 mm of
the band tip), it grows the cluster of cleavage events linked to it (each within `--link` mm,
default 0.6, of one already in it: eroded cells next to each other) in time order, and prints
for each µs of growth the cluster's extent from the band tip: the farthest event's distance
and angle (degrees from +x, the notch direction; negative = toward the impacted, lower side),
the least-squares direction of the cluster (a line through its events, oriented away from the
tip) and the growth speed of the farthest distance. Other cracks (the notch flank, far away)
are not linked and not counted.
"""

import argparse
import csv
import json
import math
import os
import sys


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("run")
    ap.add_argument("--link", type=float, default=0.6, help="link distance in mm (default 0.6)")
    ap.add_argument("--band-tip", default=None, help="band tip X,Y in mm (default: summary.json band_tip_mm)")
    a = ap.parse_args()
    try:
        summary = json.load(open(os.path.join(a.run, "summary.json")))
        rows = list(csv.DictReader(open(os.path.join(a.run, "events.csv"))))
    except (OSError, ValueError) as e:
        sys.exit(f"crack_path: cannot read {a.run}: {e}")
    if a.band_tip:
        tip = [float(v) for v in a.band_tip.split(",")]
    else:
        tip = summary.get("band_tip_mm")
    if not tip:
        sys.exit("crack_path: no band tip (give --band-tip X,Y)")
    cracks = [
        (float(r["time_us"]), float(r["x_mm"]), float(r["y_mm"]))
        for r in rows
        if r["kind"] == "cleavage"
    ]
    seed = summary.get("deciding_crack_at_mm")
    if seed:
        start = min(cracks, key=lambda c: math.hypot(c[1] - seed[0], c[2] - seed[1]))
    else:
        near = [c for c in cracks if math.hypot(c[1] - tip[0], c[2] - tip[1]) <= 3.0]
        if not near:
            sys.exit(f"crack_path: no cleavage within 3 mm of the band tip {tip}")
        start = near[0]
    cluster = [start]
    for c in sorted(cracks):
        if c[0] < start[0] or c in cluster:
            continue
        if any(math.hypot(c[1] - k[1], c[2] - k[2]) <= a.link for k in cluster):
            cluster.append(c)
    print(f"# run {a.run}: outcome {summary.get('outcome')}, band tip ({tip[0]:.2f}, {tip[1]:.2f}) mm")
    print(f"# crack starts at {start[0]:.2f} us at ({start[1]:.2f}, {start[2]:.2f}) mm; {len(cluster)} linked events (of {len(cracks)} cleavage events)")
    print("time_us,events,reach_mm,reach_angle_deg,fit_angle_deg,reach_speed_m_s")
    last = None
    t_end = cluster[-1][0]
    t = math.floor(start[0])
    while t <= math.ceil(t_end):
        part = [c for c in cluster if c[0] <= t + 1e-9] or [start]
        far = max(part, key=lambda c: math.hypot(c[1] - tip[0], c[2] - tip[1]))
        reach = math.hypot(far[1] - tip[0], far[2] - tip[1])
        ang = math.degrees(math.atan2(far[2] - tip[1], far[1] - tip[0]))
        fit = fit_angle(part, tip)
        speed = "" if last is None else f"{(reach - last) * 1e3 / 1.0:.0f}"
        print(f"{t:.0f},{len(part)},{reach:.2f},{ang:.0f},{'' if fit is None else f'{fit:.0f}'},{speed}")
        last = reach
        t += 1


def fit_angle(part, tip):
    """Principal direction of the events (degrees), pointing away from the tip."""
    if len(part) < 3:
        return None
    mx = sum(c[1] for c in part) / len(part)
    my = sum(c[2] for c in part) / len(part)
    sxx = sum((c[1] - mx) ** 2 for c in part)
    syy = sum((c[2] - my) ** 2 for c in part)
    sxy = sum((c[1] - mx) * (c[2] - my) for c in part)
    th = 0.5 * math.atan2(2 * sxy, sxx - syy)
    dx, dy = math.cos(th), math.sin(th)
    if (mx - tip[0]) * dx + (my - tip[1]) * dy < 0:
        dx, dy = -dx, -dy
    return math.degrees(math.atan2(dy, dx))


if __name__ == "__main__":
    main()
