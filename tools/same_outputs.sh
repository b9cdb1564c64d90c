#!/usr/bin/env bash
# Run the same commands with two `shearband` binaries and say what differs, for a change that
# must not change what is computed: every help text, a set of bad inputs (message and exit
# code), and full runs (single process, projectile, multi-rate, a sweep, a split run).
# summary.json is compared without its wall times, sweep.csv without its wall_s column, the
# MCAP logs message by message when decoded (needs .venv with Python's mcap), the kept sweep
# checkpoints not at all (they hold wall times).
#
#   bash tools/same_outputs.sh OLD_BINARY NEW_BINARY [WORK_DIR]
set -uo pipefail
[ $# -ge 2 ] || { echo "usage: bash tools/same_outputs.sh OLD_BINARY NEW_BINARY [WORK_DIR]" >&2; exit 2; }
for b in "$1" "$2"; do
  [ -x "$b" ] || { echo "$b: not an executable shearband binary" >&2; exit 2; }
done
old=$(realpath "$1"); new=$(realpath "$2"); work=${3:-/tmp/shearband-same-outputs}
py=$(realpath "$(dirname "$0")/..")/.venv/bin/python
run_all() { # binary dir
  local B=$1 O=$2
  rm -rf "$O"; mkdir -p "$O"; cd "$O" || exit 1
  "$B" --help > help-top.txt 2>&1
  for s in $("$B" --help | awk '/^Commands:/{f=1;next} /^$/{f=0} f{print $1}' | grep -v '^help$'); do
    "$B" "$s" --help > "help-$s.txt" 2>&1
  done
  local k=0
  while IFS= read -r line; do
    k=$((k + 1)); eval "\"$B\" $line" > "bad-$k.out" 2> "bad-$k.err"; echo $? > "bad-$k.code"
  done <<'LIST'
run zrr --velocity=-5
run smoke --ranks 0
run nosuch
run smoke --spacing 0
run smoke --end=-1us
sweep smoke --velocities 30,30
run smoke --vtu-every=-1us
run smoke --out-dir /tmp/sb-own --out /tmp/sb-own/history.csv
resume /tmp/definitely-not-a-run
check zrr --spacing 0.001mm
LIST
  "$B" run smoke -q --out-dir smoke > smoke.out 2>&1
  "$B" run zrr --spacing 2mm --end 20us -q --vtu-every 10us --out-dir zrr > zrr.out 2>&1
  "$B" run zrr --spacing 2mm --end 20us -q --loading projectile --out-dir proj > proj.out 2>&1
  "$B" run zrr --spacing 2mm --refine 4 --end 15us -q --time-stepping multi --out-dir multi > multi.out 2>&1
  "$B" sweep smoke --velocities 20,30 --out-dir sweep > sweep.out 2>&1
  "$B" run zrr --spacing 2mm --end 20us -q --ranks 2 --vtu-every 10us --out-dir split > split.out 2>&1
}
run_all "$old" "$work/old"
run_all "$new" "$work/new"
cd "$work" || exit 1
"$py" - <<'PY'
import csv, filecmp, json, os, re, sys
try:
    from mcap.reader import make_reader
except ImportError:
    make_reader = None
def files(d):
    out = []
    for r, _, fs in os.walk(d):
        out += [os.path.relpath(os.path.join(r, f), d) for f in fs]
    return set(out)
def strip_wall(text):
    text = re.sub(r"wall [0-9.]+ s \(set-up [0-9.]+ s\), [0-9.]+ M particle-steps/s", "wall", text)
    # the sweep's table: its wall column is the one before the last
    return "\n".join("\t".join(l.split("\t")[:-2] + l.split("\t")[-1:]) if "\t" in l else l
                     for l in text.split("\n"))
def drop(v):
    if isinstance(v, dict):
        return {k: drop(x) for k, x in v.items() if "wall" not in k}
    if isinstance(v, list):
        return [drop(x) for x in v]
    return v
diff = []
a, b = files("old"), files("new")
for f in sorted(a ^ b):
    diff.append(f"only in {'old' if f in a else 'new'}: {f}")
for f in sorted(a & b):
    p, q = f"old/{f}", f"new/{f}"
    if filecmp.cmp(p, q, shallow=False):
        continue
    if f.endswith("summary.json") or f.endswith("sweep.json"):
        if drop(json.load(open(p))) == drop(json.load(open(q))):
            continue
    elif f.endswith("sweep.csv"):
        rows = lambda p: [[c for i, c in enumerate(r) if i != w] for r in csv.reader(open(p))
                          for w in [next(csv.reader(open(p))).index("wall_s")]]
        if rows(p) == rows(q):
            continue
    elif f.endswith(".out"):
        if strip_wall(open(p).read()) == strip_wall(open(q).read()):
            continue
    elif f.endswith(".mcap") and make_reader:
        m = lambda p: [(c.topic, x.log_time, x.data) for _, c, x in make_reader(open(p, "rb")).iter_messages()]
        if m(p) == m(q):
            continue
    elif f.endswith(".sbc"):
        continue
    diff.append(f"differs: {f}")
print("\n".join(diff) if diff else "the same outputs")
PY
