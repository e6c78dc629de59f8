#!/usr/bin/env bash
# Compares two vmitune binaries on `simulate --json` at each of the 128 corners of the
# valid ranges (the set of benches/corners.rs: m_i, m_t in {1e-6, 1e8} kg, k_c in
# {1e-6, 1e12} N/m, d_i, k_i, d_c in {0, 1e12}, v0 in {1e-9, 1e3} m/s). Prints each
# corner whose output or exit code differs, with (contacts, first e_R, first duration)
# of both, then how many differ.
#
# Usage (from the repository root; needs python3): bash benches/corner_diff.sh OLD NEW
set -u
old=$1 new=$2
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
n=0 d=0
summary() {
    python3 -c '
import json, sys
try:
    v = json.load(open(sys.argv[1])); f = v["first_contact"]
    print((len(v["contacts"]), f.get("e_r"), f.get("duration")))
except Exception as e:
    print("no report:", str(e)[:60])' "$1"
}
for mi in 1e-6 1e8; do for mt in 1e-6 1e8; do for kc in 1e-6 1e12; do
for di in 0 1e12; do for ki in 0 1e12; do for dc in 0 1e12; do for v0 in 1e-9 1e3; do
    args="simulate --mi $mi --mt $mt --kc $kc --di $di --ki $ki --dc $dc --v0 $v0 --json"
    timeout 60 "$old" $args > "$dir/old.json" 2> /dev/null; ro=$?
    timeout 60 "$new" $args > "$dir/new.json" 2> /dev/null; rn=$?
    n=$((n + 1))
    if ! cmp -s "$dir/old.json" "$dir/new.json" || [ "$ro" != "$rn" ]; then
        d=$((d + 1))
        echo "differs: $args (exit $ro -> $rn)"
        echo "  old $(summary "$dir/old.json")"
        echo "  new $(summary "$dir/new.json")"
    fi
done; done; done; done; done; done; done
echo "$n corners, $d differ"
