#!/usr/bin/env python3
"""Compare finished runs of one case at two spacings, as issue 40's convergence criterion asks.

    python3 tools/pairs.py "LABEL=COARSE_DIR,FINE_DIR" ...

For each pair of run directories (each with summary.json, history.csv, events.csv) prints one
markdown row:

* each run's outcome (P/MS/B with the decision time, U with the final band length);
* the RMS between the two band-length histories, sampled at every whole microsecond from 0 to
  the end of the shorter history (120 us, or the earlier decision), linearly interpolated
  between the output steps, divided by the finer run's final band length;
* whether they agree: the same outcome, and for two undecided runs final lengths within 15 %
  of the finer one's;
* the number of band onsets of each run that were `softened` (the regularised band's points
  that turned fluid at full thermal softening).

    python3 tools/pairs.py --fluid "LABEL=COARSE_DIR,FINE_DIR" ...

prints instead where the two runs' band fluid is, measured apart from the tracker (whose band
is the cells with a point 50 K above T0): each run's band initiation (the tracker's), its first
fluid onset, and its fluid reach, the largest distance from the notch tip (50, 50) mm of any
fluid onset in events.csv by the end of the shorter run, with the gap between the reaches
over the finer one's and the RMS between the two reach histories (every whole microsecond)
over the finer final reach.

    python3 tools/pairs.py --reach 30,40,60 "LABEL=DIR" ...

prints each run's fluid reach (as above) at the given times (us), one row a run, and the
differences between successive rows (the runs given coarse to fine).

    python3 tools/pairs.py --running T0,T1 "LABEL=DIR" ...

prints how fast each run's band runs between T0 and T1 (us), one row a run: the tracked band
length at both times and the mean speed between them, the fluid reach at both times, the width
of the fluid zone at T1 (the area of the Gauss points that turned fluid by T1 over the fluid
reach, and the same beyond 3 mm of the notch tip, whose root turns a wider patch fluid; each
point's area is a quarter of its cell, the cell's level read from the point's place on the
levels' lattices of case.toml; 2D runs only), and the peak temperature at both times. The notch
tip is the end of case.toml's first slot.
"""
import csv
import json
import math
import os
import sys

SHORT = {"penetrates": "P", "mode-switch": "MS", "brittle": "B", "undecided": "U"}


def history(d, key="band_length_mm"):
    """(time us, `key`) of every row of run d's history.csv."""
    with open(os.path.join(d, "history.csv")) as f:
        rows = list(csv.DictReader(f))
    return [(float(r["time_us"]), float(r[key])) for r in rows]


def at(h, t):
    """The band length at time t (us), linear between samples, the last one after the end."""
    for (t0, l0), (t1, l1) in zip(h, h[1:]):
        if t0 <= t <= t1:
            return l0 if t1 == t0 else l0 + (l1 - l0) * (t - t0) / (t1 - t0)
    return h[-1][1]


def softened(d):
    with open(os.path.join(d, "events.csv")) as f:
        return sum(1 for r in csv.DictReader(f) if r["kind"] == "softened")


def fluid_onsets(d, tip=(50.0, 50.0)):
    """(time us, distance from the notch tip mm) of every fluid onset, in time order."""
    out = []
    with open(os.path.join(d, "events.csv")) as f:
        for r in csv.DictReader(f):
            if r["kind"] in ("band", "softened"):
                x, y = float(r["x_mm"]) - tip[0], float(r["y_mm"]) - tip[1]
                out.append((float(r["time_us"]), math.hypot(x, y)))
    out.sort()
    return out


def reach(onsets, t):
    """The fluid reach at time t: the farthest onset from the notch tip so far (0 before)."""
    best = 0.0
    for t0, r in onsets:
        if t0 > t:
            break
        best = max(best, r)
    return best


def fluid_table(args):
    print(
        "| case | initiation (tracker) coarse / fine | first fluid | fluid reach at the end "
        "| gap / fine | RMS / fine final |"
    )
    print("|---|---|---|---|---|---|")
    for a in args:
        label, dirs = a.split("=", 1)
        dc, df = dirs.split(",")
        sc, sf = (json.load(open(os.path.join(d, "summary.json"))) for d in (dc, df))
        end = min(history(dc)[-1][0], history(df)[-1][0])
        oc, of = fluid_onsets(dc), fluid_onsets(df)
        rc, rf = reach(oc, end), reach(of, end)
        ts = [float(t) for t in range(0, int(math.floor(end)) + 1)]
        rms = math.sqrt(sum((reach(oc, t) - reach(of, t)) ** 2 for t in ts) / len(ts))
        first = [o[0][0] if o else float("nan") for o in (oc, of)]
        print(
            f"| {label} | {sc['band_initiation_us']:.1f} / {sf['band_initiation_us']:.1f} µs "
            f"| {first[0]:.1f} / {first[1]:.1f} µs | {rc:.1f} / {rf:.1f} mm at {end:.0f} µs "
            f"| {100 * abs(rc - rf) / rf:.1f} % | {rms:.2f} / {rf:.1f} mm = {rms / rf:.3f} |"
        )
    return 0


def reach_table(times, args):
    ts = [float(t) for t in times.split(",")]
    print("| run | " + " | ".join(f"{t:g} µs" for t in ts) + " |")
    print("|---|" + "---|" * len(ts))
    rows = []
    for a in args:
        label, d = a.split("=", 1)
        end = history(d)[-1][0]
        r = [reach(fluid_onsets(d), t) if t <= end else None for t in ts]
        rows.append((label, r))
        print(f"| {label} | " + " | ".join("–" if v is None else f"{v:.2f}" for v in r) + " |")
    for (la, ra), (lb, rb) in zip(rows, rows[1:]):
        cells = ["–" if x is None or y is None else f"{y - x:.2f}" for x, y in zip(ra, rb)]
        print(f"| {la} → {lb} | " + " | ".join(cells) + " |")
    return 0


def level_spacings(case):
    """Every refinement level's particle spacing (mm), finest first. Each `[[refine]]` factor
    divides the spacing of the level before it (the levels nest, the notch-tip disc included)."""
    h = case["spacing_mm"]
    out = [h]
    for r in case.get("refine", []):
        h /= r["factor"]
        out.append(h)
    return sorted(set(out))


def gauss_spacing(case, x, y, tol=3e-4):
    """The spacing (mm) of the cell that holds the 2x2 Gauss point at (x, y) mm (reference
    position). A Gauss point sits at 0.5 -/+ 1/(2 sqrt 3) of its cell on each axis, which singles
    out its level's lattice (with factors of 2 no coarser level's points fall on a finer one's);
    None if no level's lattice holds it to `tol` mm."""
    g = 0.5 / math.sqrt(3.0)
    ox, oy = case.get("origin_mm", [0.0, 0.0])[:2]
    for h in level_spacings(case):
        ok = True
        for v in ((x - ox) / h, (y - oy) / h):
            f = v - math.floor(v)
            if min(abs(f - (0.5 - g)), abs(f - (0.5 + g))) * h > tol:
                ok = False
                break
        if ok:
            return h
    return None


def running_table(times, args, near=3.0):
    import tomllib  # Python 3.11+; only this mode needs it

    t0, t1 = (float(t) for t in times.split(","))
    print(
        "| run | band at T0 / T1 | mean speed | fluid reach at T0 / T1 "
        f"| fluid width at T1 (all / beyond {near:g} mm) | peak T at T0 / T1 |"
    )
    print("|---|---|---|---|---|---|")
    for a in args:
        label, d = a.split("=", 1)
        with open(os.path.join(d, "case.toml"), "rb") as f:
            case = tomllib.load(f)
        if case.get("dim", 2) != 2:
            print(f"| {label} | a {case['dim']}D run: this mode measures 2D runs only | | | | |")
            continue
        slots = case.get("slots", [])
        tip = tuple(slots[0]["b_mm"][:2]) if slots else (50.0, 50.0)
        h = history(d)
        if h[-1][0] < t1:
            print(f"| {label} | ends at {h[-1][0]:.1f} µs, before T1 | | | | |")
            continue
        peak = history(d, "peak_temperature_K")
        l0, l1 = at(h, t0), at(h, t1)
        area = far = 0.0
        unplaced = 0
        on = []
        with open(os.path.join(d, "events.csv")) as f:
            for r in csv.DictReader(f):
                if r["kind"] not in ("band", "softened"):
                    continue
                t, x, y = float(r["time_us"]), float(r["x_mm"]), float(r["y_mm"])
                dist = math.hypot(x - tip[0], y - tip[1])
                on.append((t, dist))
                if t > t1:
                    continue
                s = gauss_spacing(case, x, y)
                if s is None:
                    unplaced += 1
                    continue
                area += s * s / 4.0
                if dist > near:
                    far += s * s / 4.0
        on.sort()
        r0, r1 = reach(on, t0), reach(on, t1)
        width = area / r1 if r1 > 0 else float("nan")
        wfar = far / (r1 - near) if r1 > near else float("nan")
        speed = (l1 - l0) / (t1 - t0) * 1e3  # mm/us -> m/s
        note = f" ({unplaced} onsets on no level's lattice)" if unplaced else ""
        print(
            f"| {label} | {l0:.2f} / {l1:.2f} mm | {speed:.0f} m/s | {r0:.2f} / {r1:.2f} mm "
            f"| {width:.3f} / {wfar:.3f} mm{note} | {at(peak, t0):.0f} / {at(peak, t1):.0f} K |"
        )
    return 0


def outcome(s):
    o = SHORT.get(s["outcome"], s["outcome"])
    if o == "U":
        return o, f"U, {s['band_length_mm']:.1f} mm"
    return o, f"{o} {s['decided_at_us']:.1f} µs"


def main(args):
    if not args:
        print(__doc__)
        return 2
    if args[0] == "--fluid":
        return fluid_table(args[1:])
    if args[0] == "--running":
        if len(args) < 3 or "," not in args[1]:
            print(__doc__)
            return 2
        return running_table(args[1], args[2:])
    if args[0] == "--reach":
        return reach_table(args[1], args[2:])
    print("| case | coarse | fine | RMS / fine final | agree | softened onsets |")
    print("|---|---|---|---|---|---|")
    for a in args:
        label, dirs = a.split("=", 1)
        dc, df = dirs.split(",")
        sc, sf = (json.load(open(os.path.join(d, "summary.json"))) for d in (dc, df))
        hc, hf = history(dc), history(df)
        end = min(hc[-1][0], hf[-1][0])
        ts = [float(t) for t in range(0, int(math.floor(end)) + 1)]
        rms = math.sqrt(sum((at(hc, t) - at(hf, t)) ** 2 for t in ts) / len(ts))
        (oc, tc), (of, tf) = outcome(sc), outcome(sf)
        lf, lc = sf["band_length_mm"], sc["band_length_mm"]
        if oc != of:
            agree = "**no**"
        elif oc == "U":
            gap = abs(lc - lf) / lf if lf > 0 else float("inf")
            agree = f"yes ({100 * gap:.0f} %)" if gap <= 0.15 else f"**no** ({100 * gap:.1f} %)"
        else:
            agree = "yes"
        ratio = rms / lf if lf > 0 else float("inf")
        print(
            f"| {label} | {tc} | {tf} | {rms:.2f} / {lf:.1f} mm = {ratio:.3f} | {agree} "
            f"| {softened(dc)} / {softened(df)} |"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
