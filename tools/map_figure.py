#!/usr/bin/env python3
"""The failure-mode map at several spacings in one figure and one table.

Usage:
  python3 tools/map_figure.py --out docs/figures/map.svg --table docs/figures/map.md \
      "2 mm, strip 0.5 mm=runs/map/s2r4/grid.csv" "1 mm, strip 0.25 mm=runs/map/s1r4c/grid.csv" ...

Each argument is LABEL=FILE, FILE a `grid.csv` of `shearband sweep --heights --loadings`
(columns loading, height_mm, velocity_m_s, outcome, decided_us, ...). Several files may carry
one label (they are merged). The figure has one panel per loading, the plate height up and the
impact velocity across; each spacing is one marker shape at its own offset within a cell, the
colour is the outcome. The table (Markdown) has a row per loading and height and a column per
velocity, each cell the outcomes per spacing, in the order given ("-": not run).
"""
import argparse
import csv
import sys

COLOURS = {"penetrates": "#d62728", "mode-switch": "#1f77b4", "brittle": "#222222", "undecided": "none"}
SHORT = {"penetrates": "P", "mode-switch": "MS", "brittle": "B", "undecided": "U"}
SHAPES = ["circle", "square", "diamond", "triangle"]


def read(specs):
    labels, rows = [], {}
    for s in specs:
        if "=" not in s:
            sys.exit(f"map_figure: `{s}`: expected LABEL=grid.csv")
        label, path = s.split("=", 1)
        if label not in labels:
            labels.append(label)
        with open(path, newline="") as f:
            for r in csv.DictReader(f):
                key = (r["loading"], float(r["height_mm"]), float(r["velocity_m_s"]), label)
                rows[key] = r
    return labels, rows


def marker(shape, x, y, r, fill, stroke):
    f = fill if fill != "none" else "white"
    sw = 2.0
    if shape == "circle":
        return f'<circle cx="{x:.1f}" cy="{y:.1f}" r="{r:.1f}" fill="{f}" stroke="{stroke}" stroke-width="{sw}"/>'
    if shape == "square":
        return f'<rect x="{x - r:.1f}" y="{y - r:.1f}" width="{2 * r:.1f}" height="{2 * r:.1f}" fill="{f}" stroke="{stroke}" stroke-width="{sw}"/>'
    if shape == "diamond":
        q = r * 1.3
        return f'<polygon points="{x:.1f},{y - q:.1f} {x + q:.1f},{y:.1f} {x:.1f},{y + q:.1f} {x - q:.1f},{y:.1f}" fill="{f}" stroke="{stroke}" stroke-width="{sw}"/>'
    q = r * 1.3
    return f'<polygon points="{x:.1f},{y - q:.1f} {x + q:.1f},{y + q * 0.8:.1f} {x - q:.1f},{y + q * 0.8:.1f}" fill="{f}" stroke="{stroke}" stroke-width="{sw}"/>'


def figure(labels, rows, title):
    loadings = sorted({k[0] for k in rows}, key=lambda l: ["clamp", "projectile", "release"].index(l) if l in ["clamp", "projectile", "release"] else 9)
    heights = sorted({k[1] for k in rows})
    vels = sorted({k[2] for k in rows})
    vmin, vmax = min(vels) - 2.5, max(vels) + 2.5
    pw, ph, left, top, gap = 520, 330, 100, 90, 60
    W = left + len(loadings) * (pw + gap) + 10
    H = top + ph + 90 + 22 * len(labels)
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" viewBox="0 0 {W} {H}" font-family="sans-serif">',
           f'<rect width="{W}" height="{H}" fill="white"/>',
           f'<text x="{W / 2}" y="28" text-anchor="middle" font-size="20">{title}</text>']
    yof = {h: top + ph * (i + 0.5) / len(heights) for i, h in enumerate(reversed(heights))}
    for li, l in enumerate(loadings):
        x0 = left + li * (pw + gap)
        X = lambda v: x0 + (v - vmin) / (vmax - vmin) * pw
        out.append(f'<text x="{x0 + pw / 2}" y="{top - 14}" text-anchor="middle" font-size="16">{l}</text>')
        out.append(f'<rect x="{x0}" y="{top}" width="{pw}" height="{ph}" fill="none" stroke="#888"/>')
        for v in range(int(vmin + 2.5), int(vmax) + 1, 5):
            out.append(f'<line x1="{X(v):.1f}" y1="{top}" x2="{X(v):.1f}" y2="{top + ph}" stroke="#eee"/>')
            out.append(f'<text x="{X(v):.1f}" y="{top + ph + 18}" text-anchor="middle" font-size="12">{v}</text>')
        out.append(f'<text x="{x0 + pw / 2}" y="{top + ph + 40}" text-anchor="middle" font-size="13">impact velocity (m/s)</text>')
        for h in heights:
            y = yof[h]
            out.append(f'<line x1="{x0}" y1="{y:.1f}" x2="{x0 + pw}" y2="{y:.1f}" stroke="#eee"/>')
            if li == 0:
                out.append(f'<text x="{x0 - 8}" y="{y + 4:.1f}" text-anchor="end" font-size="12">{h:g} mm</text>')
            for si, s in enumerate(labels):
                dy = (si - (len(labels) - 1) / 2) * 20
                for (ll, hh, v, lab), r in rows.items():
                    if ll != l or hh != h or lab != s:
                        continue
                    oc = r["outcome"]
                    out.append(marker(SHAPES[si % 4], X(v), y + dy, 6, COLOURS.get(oc, "#bbb"), "#555" if oc == "undecided" else COLOURS.get(oc, "#bbb")))
    out.append(f'<text x="18" y="{top + ph / 2}" text-anchor="middle" font-size="13" transform="rotate(-90 18 {top + ph / 2})">plate height</text>')
    ly = top + ph + 62
    lx = left
    for oc, c in COLOURS.items():
        out.append(marker("circle", lx + 6, ly, 6, c, "#555" if oc == "undecided" else c))
        out.append(f'<text x="{lx + 18}" y="{ly + 4}" font-size="12">{oc}</text>')
        lx += 120
    for si, s in enumerate(labels):
        y = ly + 22 * (si + 1)
        out.append(marker(SHAPES[si % 4], left + 6, y, 6, "white", "#555"))
        out.append(f'<text x="{left + 18}" y="{y + 4}" font-size="12">{s}</text>')
    out.append("</svg>")
    return "\n".join(out)


def table(labels, rows):
    loadings = sorted({k[0] for k in rows})
    heights = sorted({k[1] for k in rows})
    vels = sorted({k[2] for k in rows})
    lines = ["| loading | height mm | " + " | ".join(f"{v:g}" for v in vels) + " |",
             "|---|---|" + "---|" * len(vels)]
    for l in loadings:
        for h in heights:
            cells = []
            for v in vels:
                got = []
                for s in labels:
                    r = rows.get((l, h, v, s))
                    if r is None:
                        got.append("-")
                    else:
                        d = r.get("decided_us", "-")
                        got.append(SHORT.get(r["outcome"], r["outcome"]) + (f" {float(d):.0f}" if d not in ("", "-") else ""))
                cells.append(" / ".join(got))
            if any(c.replace("-", "").replace("/", "").strip() for c in cells):
                lines.append(f"| {l} | {h:g} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n\nEach cell: " + " / ".join(labels) + " (P penetrates, MS mode switch, B brittle, U undecided; the number is when it was decided, µs).\n"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("grids", nargs="+", help="LABEL=grid.csv")
    ap.add_argument("--out", required=True)
    ap.add_argument("--table")
    ap.add_argument("--title", default="failure-mode map of zrr (the outcome of each run)")
    a = ap.parse_args()
    labels, rows = read(a.grids)
    if not rows:
        sys.exit("map_figure: no rows")
    with open(a.out, "w") as f:
        f.write(figure(labels, rows, a.title))
    if a.table:
        with open(a.table, "w") as f:
            f.write(table(labels, rows))


if __name__ == "__main__":
    main()
