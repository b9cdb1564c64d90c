#!/usr/bin/env bash
# Peer benchmark, side by side on the same machine in the same run: LAMMPS MACHDYN
# (smd/tlsph, from the PyPI wheel `lammps[mpi]`) and shearband on the plane elastic wave
# (docs/benchmarks.md: the problem, the decks' design and their pitfalls).
#
#   bash benches/peers/run.sh [SPACINGS_MM...]      (default: 1 0.5, the peer's spacings)
#
#   SB_SPACINGS="2 1.25 1 0.8 0.625 0.5 0.4 0.25"
#                                shearband's spacings (default: steps of 1.25-1.6x, each
#                                dividing the 100 x 20 mm strip), each run with the preset's
#                                settings, with a bulk viscosity b1 = 0.24, and with the
#                                wave settings (b1 = 0.12, dilation 0.9, dt 0.8 h/c_d;
#                                docs/benchmarks.md, "Whole-profile error")
#   PEER_CFL="0.2 0.5"           the peer's time steps, c_d dt / dx (0.2: the MACHDYN
#                                examples' default; 0.5: the faster setting, docs/benchmarks.md)
#
# Installs the peer into benches/peers/.venv (not part of the main set-up, ~150 MB), writes
# decks and dumps into target/peers/, prints one table (particles, steps, wall time of the
# time loop, particle-steps/s, plateau, front and whole-profile errors) and the wall-time
# ratios at equal spacing and at equal error.
set -euo pipefail
cd "$(dirname "$0")/../.."
ROOT=$PWD
VENV=$ROOT/benches/peers/.venv
OUT=$ROOT/target/peers
mkdir -p "$OUT"
SPACINGS=("$@")
[ ${#SPACINGS[@]} -eq 0 ] && SPACINGS=(1 0.5)

if [ ! -x "$VENV/bin/lmp" ]; then
  python3 -m venv "$VENV"
  "$VENV/bin/pip" install --quiet "lammps[mpi]==2025.7.22.4.0" numpy
fi
cargo build --quiet --release -p shearband-cli
SB=$ROOT/target/release/shearband

deck() { # dx(mm) cfl -> 2D deck with ghost piston columns and ghost roller rows (docs/benchmarks.md)
python3 - "$1" "$2" <<'PY'
import sys
dx, cfl = float(sys.argv[1]), float(sys.argv[2]); cd = 5.8638; L, H = 100.0, 20.0
dt = cfl * dx / cd; steps = round(12.0 / dt); dt = 12.0 / steps
h = 2.01 * dx
print(f"""dimension 2
units si
boundary sm sm p
atom_style smd
atom_modify map array
comm_modify vel yes
newton off
neighbor {1.005*dx} bin
neigh_modify every 10 delay 0 check yes
lattice sq {dx} origin 0.5 0.5 0.0
region box block {-2*dx} {L+dx} {-2*dx} {H+2*dx} -0.5 0.5 units box
create_box 1 box
region plate block {-2*dx} {L} {-2*dx} {H+2*dx} -0.5 0.5 units box
create_atoms 1 region plate
group tlsph type 1
set group all volume {dx*dx}
set group all smd/mass/density 7.83
set group all diameter {h}
fix x0 all store/state 0 x y z
region piston block EDGE 0.0 EDGE EDGE EDGE EDGE units box
group piston region piston
variable vpush equal 0.01*((time/0.5)*(time<0.5)+(time>=0.5))
fix push piston smd/setvel v_vpush 0.0 NULL
region ywall block EDGE EDGE 0.0 {H} EDGE EDGE side out units box
group ywall region ywall
group ywallf subtract ywall piston
fix yroll ywallf smd/setvel NULL 0.0 NULL
pair_style smd/tlsph
pair_coeff 1 1 *COMMON 7.83 200.0 0.3 0.06 0.0 10.0 1.0 *STRENGTH_LINEAR *EOS_LINEAR *END
fix integ tlsph smd/integrate_tlsph
timestep {dt}
compute S all smd/tlsph/stress
thermo 1000
thermo_style custom step time cpu
run {steps}
write_dump all custom final.dump id f_x0[1] f_x0[2] f_x0[3] c_S[1] c_S[2] modify sort id""")
PY
}

post() { # dump, log -> "particles steps loop_s plateau_err_% front_err_mm profile_l1_% plateau_own_%"
"$VENV/bin/python" - "$1" "$2" <<'PY'
import sys, re, numpy as np
dump, log = sys.argv[1], sys.argv[2]
lines = open(dump).read().splitlines()
i = next(k for k, l in enumerate(lines) if l.startswith("ITEM: ATOMS"))
a = np.array([[float(v) for v in l.split()] for l in lines[i + 1:]])
X, Y, sxx = a[:, 1], a[:, 2], a[:, 4]
plate = (X > 0) & (X <= 100) & (Y > 0) & (Y < 20)
cd, t, rise = 5.8638, 12.0, 0.5
exact = -459.14e-3  # GPa, the linear -rho c_d V
pl = sxx[plate & (X >= 10) & (X <= 50)].mean()
cols = np.unique(np.round(X[plate], 6))
prof = np.array([sxx[plate & (np.abs(X - c) < 1e-6)].mean() for c in cols])
half = 0.5 * exact
k = np.where(prof <= half)[0].max()
front = cols[k] + (half - prof[k]) * (cols[k + 1] - cols[k]) / (prof[k + 1] - prof[k]) if k + 1 < len(cols) else cols[k]
want = cd * (t - 0.5 * rise)
# the whole strip against the linear ramped wave (host-cli/src/studies/analysis.rs, ramped_wave and
# profile_l1): evenly spaced columns, so the plain mean is the midpoint rule
ramp = exact * np.clip((t - cols / cd) / rise, 0.0, 1.0)
l1 = np.abs(prof - ramp).mean() / abs(exact)
# this model's own converged plateau is off the linear value by +eps/4, eps = V/c_d (docs/benchmarks.md:
# +0.043 % at every spacing, its hypoelastic finite-strain departure), to O(eps^2) = 3e-6
eps = 0.01 / cd
own = pl / (exact * (1 + eps / 4)) - 1
txt = open(log).read()
loop = float(re.search(r"Loop time of ([0-9.eE+-]+)", txt).group(1))
steps = int(re.search(r"for ([0-9]+) steps with ([0-9]+) atoms", txt).group(1))
atoms = int(re.search(r"for ([0-9]+) steps with ([0-9]+) atoms", txt).group(2))
print(atoms, steps, loop, 100 * (pl / exact - 1), front - want, 100 * l1, 100 * own)
PY
}

SB_SPACINGS=${SB_SPACINGS:-"2 1.25 1 0.8 0.625 0.5 0.4 0.25"}
PEER_CFL=${PEER_CFL:-"0.2 0.5"}
RES=$OUT/results.txt
: > "$RES"
for cfl in $PEER_CFL; do
  for dx in "${SPACINGS[@]}"; do
    d=$OUT/dx${dx}_cfl$cfl; mkdir -p "$d"
    deck "$dx" "$cfl" > "$d/in.deck"
    (cd "$d" && OMP_NUM_THREADS=1 "$VENV/bin/lmp" -in in.deck -log log.lammps > stdout.txt)
    echo "LAMMPS_smd/tlsph_cfl_$cfl $dx $(post "$d/final.dump" "$d/log.lammps")" >> "$RES"
  done
done
for dx in $SB_SPACINGS; do
  echo "shearband $dx $("$SB" bench --peer-case "${dx}mm")" >> "$RES"
  echo "shearband_b1_0.24 $dx $("$SB" bench --peer-case "${dx}mm" --bulk-viscosity 0.24)" >> "$RES"
  echo "shearband_wave_settings $dx $("$SB" bench --peer-case "${dx}mm" --bulk-viscosity 0.12 \
    --dilation 0.9 --dt-safety 0.8)" >> "$RES"
done

python3 - "$RES" <<'PY'
import math, sys
rows = []
for l in open(sys.argv[1]):
    c = l.split()
    code, dx = c[0].replace("_", " "), float(c[1])
    n, s = int(c[2]), int(c[3])
    w, pl, fe, l1, own = (float(v) for v in c[4:9])
    rows.append(dict(code=code, dx=dx, n=n, s=s, w=w, pl=pl, fe=fe, l1=l1, own=own))
print("| code | spacing mm | particles | steps | wall s (time loop) | M particle-steps/s "
      "| plateau err % (linear) | plateau err % (own limit) | front err mm | profile L1 % |")
print("|---|---|---|---|---|---|---|---|---|---|")
for r in rows:
    print(f"| {r['code']} | {r['dx']:g} | {r['n']} | {r['s']} | {r['w']:.3f} | "
          f"{r['n'] * r['s'] / r['w'] / 1e6:.3f} | {r['pl']:+.3f} | {r['own']:+.3f} | "
          f"{r['fe']:+.3f} | {r['l1']:.2f} |")
peer = [r for r in rows if r["code"].startswith("LAMMPS")]
ours = [r for r in rows if r["code"].startswith("shearband")]
print()
for p in peer:
    same = [r for r in ours if r["code"] == "shearband" and r["dx"] == p["dx"]]
    for r in same:
        print(f"spacing {p['dx']:g} mm (about equal particle count; {p['code']}, shearband's "
              f"preset settings): shearband "
              f"{p['w'] / r['w']:.1f}x faster (time loop, one thread each)")
# equal error: for each peer run and error measure, the cheapest shearband run (either
# variant) whose error is no larger; errors in magnitude, the plateau against each model's
# own converged value
# (plateau errors below 0.001 % count as 0.001 %: the peer's reference, 1 + eps/4, is known
# only to O(eps^2) = 0.0003 %, so smaller differences are not resolved)
FLOOR = {"fe": 0.0, "own": 1e-3, "l1": 0.0}
for key, name, unit in [("fe", "front error", "mm"), ("own", "plateau error", "%"),
                        ("l1", "profile L1 error", "%")]:
    for r in rows:
        r[key] = math.copysign(max(abs(r[key]), FLOOR[key]), r[key])
    for p in peer:
        ok = [r for r in ours if abs(r[key]) <= abs(p[key])]
        if not ok:
            print(f"{name} {abs(p[key]):.4g} {unit} ({p['code']} {p['dx']:g} mm): no shearband run "
                  f"here reaches it")
            continue
        r = min(ok, key=lambda r: r["w"])
        ratio = p["w"] / r["w"]
        how = f"{ratio:.1f}x faster" if ratio >= 1 else f"{1 / ratio:.1f}x slower"
        # and at exactly equal error: log(wall) against log(error), linear between the two
        # spacings of one shearband variant whose errors bracket the peer's
        e, best = abs(p[key]), (r["w"], f"{r['code']} {r['dx']:g} mm")
        for v in sorted({r["code"] for r in ours}):
            runs = sorted((r for r in ours if r["code"] == v), key=lambda r: -r["dx"])
            for a, b in zip(runs, runs[1:]):
                ea, eb = abs(a[key]), abs(b[key])
                if min(ea, eb) <= e <= max(ea, eb) and ea != eb and min(ea, eb) > 0:
                    f = (math.log(e) - math.log(ea)) / (math.log(eb) - math.log(ea))
                    w = math.exp(math.log(a["w"]) + f * (math.log(b["w"]) - math.log(a["w"])))
                    if w < best[0]:
                        best = (w, f"{v}, between {a['dx']:g} and {b['dx']:g} mm")
        q = p["w"] / best[0]
        at = f"{q:.1f}x faster" if q >= 1 else f"{1 / q:.1f}x slower"
        print(f"{name} {abs(p[key]):.4g} {unit} ({p['code']} {p['dx']:g} mm): the cheapest "
              f"shearband run at or below it is {r['code']} {r['dx']:g} mm ({abs(r[key]):.4g}), "
              f"{how}; at equal error ({best[1]}): {at}")
PY
