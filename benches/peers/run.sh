#!/usr/bin/env bash
# Peer benchmark, side by side on the same machine in the same run: LAMMPS MACHDYN
# (smd/tlsph, from the PyPI wheel `lammps[mpi]`) and shearband on the plane elastic wave
# (docs/benchmarks.md, ../shared/PEERS.md for the problem, the decks' design and pitfalls).
#
#   bash benches/peers/run.sh [SPACINGS_MM...]      (default: 1 0.5)
#
# Installs the peer into benches/peers/.venv (not part of the main set-up, ~150 MB), writes
# decks and dumps into target/peers/, prints one table: particles, steps, wall time of the
# time loop, particle-steps/s, plateau and front errors, and the wall-time ratio.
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

deck() { # dx(mm) -> 2D deck with ghost piston columns and ghost roller rows (PEERS.md)
python3 - "$1" <<'PY'
import sys
dx = float(sys.argv[1]); cd = 5.8638; L, H = 100.0, 20.0
dt = 0.2 * dx / cd; steps = round(12.0 / dt); dt = 12.0 / steps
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

post() { # dump, log -> "particles steps loop_s plateau_err_% front_err_mm"
"$VENV/bin/python" - "$1" "$2" <<'PY'
import sys, re, numpy as np
dump, log = sys.argv[1], sys.argv[2]
lines = open(dump).read().splitlines()
i = next(k for k, l in enumerate(lines) if l.startswith("ITEM: ATOMS"))
a = np.array([[float(v) for v in l.split()] for l in lines[i + 1:]])
X, Y, sxx = a[:, 1], a[:, 2], a[:, 4]
plate = (X > 0) & (Y > 0) & (Y < 20)
exact = -459.14e-3  # GPa
pl = sxx[plate & (X >= 10) & (X <= 50)].mean()
cols = np.unique(np.round(X[plate], 6))
prof = np.array([sxx[plate & (np.abs(X - c) < 1e-6)].mean() for c in cols])
half = 0.5 * exact
k = np.where(prof <= half)[0].max()
front = cols[k] + (half - prof[k]) * (cols[k + 1] - cols[k]) / (prof[k + 1] - prof[k]) if k + 1 < len(cols) else cols[k]
want = 5.8638 * (12.0 - 0.25)
txt = open(log).read()
loop = float(re.search(r"Loop time of ([0-9.eE+-]+)", txt).group(1))
steps = int(re.search(r"for ([0-9]+) steps with ([0-9]+) atoms", txt).group(1))
atoms = int(re.search(r"for ([0-9]+) steps with ([0-9]+) atoms", txt).group(2))
print(atoms, steps, loop, 100 * (pl / exact - 1), front - want)
PY
}

printf "| code | spacing mm | particles | steps | wall s (time loop) | M particle-steps/s | plateau err %% | front err mm |\n|---|---|---|---|---|---|---|---|\n"
declare -A LW SW LF SF
for dx in "${SPACINGS[@]}"; do
  d=$OUT/dx$dx; mkdir -p "$d"
  deck "$dx" > "$d/in.deck"
  (cd "$d" && OMP_NUM_THREADS=1 "$VENV/bin/lmp" -in in.deck -log log.lammps > stdout.txt)
  read -r n s w pe fe < <(post "$d/final.dump" "$d/log.lammps")
  LW[$dx]=$w; LF[$dx]=$fe
  printf "| LAMMPS smd/tlsph | %s | %s | %s | %.3f | %.3f | %+.3f | %+.3f |\n" "$dx" "$n" "$s" "$w" "$(python3 -c "print($n*$s/$w/1e6)")" "$pe" "$fe"
  line=$("$SB" bench --peer-case "${dx}mm")
  read -r n s w pe fe <<< "$line"
  SW[$dx]=$w; SF[$dx]=$fe
  printf "| shearband | %s | %s | %s | %.3f | %.3f | %+.3f | %+.3f |\n" "$dx" "$n" "$s" "$w" "$(python3 -c "print($n*$s/$w/1e6)")" "$pe" "$fe"
done
echo
for dx in "${SPACINGS[@]}"; do
  printf "spacing %s mm (about equal particle count): shearband %.1fx faster (time loop, one thread each)\n" "$dx" "$(python3 -c "print(${LW[$dx]}/${SW[$dx]})")"
done
# equal error: for each shearband run, the LAMMPS run with the nearest |front error|
for a in "${SPACINGS[@]}"; do
  best=""; bd=1e9
  for b in "${SPACINGS[@]}"; do
    d=$(python3 -c "print(abs(abs(${SF[$a]})-abs(${LF[$b]})))")
    if python3 -c "import sys; sys.exit(0 if $d < $bd else 1)"; then bd=$d; best=$b; fi
  done
  printf "front error %.2f mm (shearband %s mm) vs %.2f mm (LAMMPS %s mm): shearband %.1fx faster at about equal error\n" \
    "${SF[$a]}" "$a" "${LF[$best]}" "$best" "$(python3 -c "print(${LW[$best]}/${SW[$a]})")"
done
