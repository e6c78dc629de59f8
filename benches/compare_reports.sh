#!/usr/bin/env bash
# Byte-for-byte comparison of the reports of two vmitune binaries, for refactorings that
# must leave every output as it was.
#
# Usage (from anywhere; the problem files are read from this repository):
#
#   bash benches/compare_reports.sh BASE_BIN NEW_BIN [WORKDIR]
#
# e.g. a baseline built once from the commit before the refactoring, then the new build:
#
#   git worktree add /tmp/base <commit> && (cd /tmp/base && cargo build --release)
#   cargo build --release
#   bash benches/compare_reports.sh /tmp/base/target/release/vmitune target/release/vmitune
#
# It runs both binaries on the same commands and compares, with `cmp`, each command's
# stdout, stderr, exit code and every file it writes (CSV traces, SVG plots, HTML
# reports), printing one line per command (`same  ID` or `DIFFERS: ID (what, where)`),
# then a summary and the time per part. Exit 0 if everything is the same, 1 if anything
# differs, 2 on a usage error.
#
# The commands, for every problem file in problems/ (and a problems-nonlinear/ of older
# checkouts, if present; a "design problem" is a file with a `design` section, a "hand problem" one with
# a `hand`; files without a hand get `--hand-mass 2 --hand-damping 50 --hand-stiffness 500`
# where a hand is needed):
#   - simulate: text, --json, --trace FILE.csv;
#   - plot trace, fig5, fig6, fig9, fig10, map (--out FILE.svg; map with --y-range 1:1000
#     where the hand's d_i is 0); a refusal (the paper's figures through a non-linear law,
#     Figs. 9 and 10 without a hand in the file: exit 2) is compared like any output;
#   - design problems, linear: recommend --json --quiet and text recommend at the default
#     grid, the text one of upper-stage-1500kg with --html FILE; through a non-linear law
#     (Runge–Kutta runs, minutes at the defaults) one recommend --grid 3 --samples 5
#     --output FILE.json, its text and its JSON report compared;
#   - validate --json and text validate at the design the BASE binary recommended (parsed
#     from its JSON report) and at the fixed design 2,50,500 (--samples 20
#     --sweep-points 3 through a non-linear law);
#   - sweep: the README's four sweeps; sweep --json of paper-fig5 (all, scaled 0.25..10,
#     40 steps), paper-fig9 and paper-fig10 (d_i 0..100, 51 steps); and a sweep of
#     problems-nonlinear/hertz-geometry.json (text and --json).
#
# Outputs that embed a path given on the command line are compared fairly:
# both binaries run in directories of the same layout (WORKDIR/base and WORKDIR/new, each
# with `problems` and `problems-nonlinear` linked to this repository's), with the same
# relative arguments and output names. WORKDIR defaults to a new temporary directory and
# is kept, so a difference can be inspected: `diff WORKDIR/base/out/ID.stdout
# WORKDIR/new/out/ID.stdout`, `cmp -l`, etc. Both binaries must report the same
# `--version` for the HTML reports to compare equal (the report names the version).
set -uo pipefail

if [ $# -lt 2 ] || [ $# -gt 3 ]; then
  echo "usage: $0 BASE_BIN NEW_BIN [WORKDIR]" >&2
  exit 2
fi
abs() { case "$1" in /*) echo "$1" ;; *) echo "$PWD/$1" ;; esac; }
BASE=$(abs "$1")
NEW=$(abs "$2")
for b in "$BASE" "$NEW"; do
  if [ ! -x "$b" ]; then echo "$0: $b: not an executable" >&2; exit 2; fi
done
REPO=$(cd "$(dirname "$0")/.." && pwd)
WORK=$(abs "${3:-$(mktemp -d /tmp/compare_reports.XXXXXX)}")
rm -rf "$WORK/base" "$WORK/new"
for side in base new; do
  mkdir -p "$WORK/$side/out" "$WORK/$side/files"
  for d in problems problems-nonlinear; do
    [ -d "$REPO/$d" ] && ln -s "$REPO/$d" "$WORK/$side/$d"
  done
done

HAND="--hand-mass 2 --hand-damping 50 --hand-stiffness 500"
# Non-linear laws (a file whose contact gives a law other than the linear one): smaller
# recommend and validate runs.
is_nonlinear() {
  case "$1" in problems-nonlinear/*) return 0 ;; esac
  python3 -c "import json,sys; l=json.load(open('$REPO/$1')).get('contact',{}).get('law'); sys.exit(0 if l and 'linear' not in l else 1)"
}
has_key() { python3 -c "import json,sys; sys.exit(0 if '$2' in json.load(open('$1')) else 1)"; }

ids=()
declare -A args part
add() { # add PART ID ARGS...
  local p=$1 id=$2
  shift 2
  ids+=("$id")
  part[$id]=$p
  args[$id]="$*"
}

# Runs one command with one binary in its directory: stdout, stderr and exit code to out/.
run_one() { # run_one SIDE BIN ID
  local dir="$WORK/$1" id=$3
  # shellcheck disable=SC2086 # the arguments are words without spaces, split on purpose
  (cd "$dir" && "$2" ${args[$id]} > "out/$id.stdout" 2> "out/$id.stderr"; echo $? > "out/$id.rc")
}

# Compares one command's outputs between the two sides; prints its line.
n_same=0
n_diff=0
compare_one() { # compare_one ID
  local id=$1 what="" f rel msg
  for f in stdout stderr rc; do
    if ! msg=$(cd "$WORK" && cmp "base/out/$id.$f" "new/out/$id.$f" 2>&1); then
      what+="${what:+; }$f: $msg"
    fi
  done
  # Every file either side wrote for this command (files/ID.*).
  for rel in $( (cd "$WORK/base" && ls files/"$id".* 2>/dev/null; cd "$WORK/new" && ls files/"$id".* 2>/dev/null) | sort -u); do
    if [ ! -e "$WORK/base/$rel" ] || [ ! -e "$WORK/new/$rel" ]; then
      what+="${what:+; }$rel: written by one binary only"
    elif ! msg=$(cd "$WORK" && cmp "base/$rel" "new/$rel" 2>&1); then
      what+="${what:+; }$rel: $msg"
    fi
  done
  if [ -z "$what" ]; then
    n_same=$((n_same + 1))
    echo "same     $id"
  else
    n_diff=$((n_diff + 1))
    echo "DIFFERS: $id ($what)"
  fi
}

declare -A ms
run_ids() { # run_ids ID... : both binaries on each, compared
  local id t0 t1
  for id in "$@"; do
    t0=$(date +%s%N)
    run_one base "$BASE" "$id"
    run_one new "$NEW" "$id"
    t1=$(date +%s%N)
    ms[${part[$id]}]=$(( ${ms[${part[$id]}]:-0} + (t1 - t0) / 1000000 ))
    compare_one "$id"
  done
}

files=()
for d in problems problems-nonlinear; do
  [ -d "$REPO/$d" ] || continue
  for f in "$REPO/$d"/*.json; do
    [ -e "$f" ] && files+=("$d/$(basename "$f")")
  done
done
if [ ${#files[@]} -eq 0 ]; then echo "$0: no problem files in $REPO/problems*" >&2; exit 2; fi

echo "base: $BASE ($("$BASE" --version 2>&1))"
echo "new:  $NEW ($("$NEW" --version 2>&1))"
echo "work: $WORK"

# Phase 1: everything that needs no design from a recommend report.
design_files=()
for f in "${files[@]}"; do
  name=$(basename "$f" .json)
  hand=""
  has_key "$REPO/$f" hand || hand=$HAND
  has_key "$REPO/$f" design && design_files+=("$f")
  add simulate "simulate-text.$name" simulate --problem "$f" $hand
  add simulate "simulate-json.$name" simulate --problem "$f" $hand --json
  add simulate "simulate-trace.$name" simulate --problem "$f" $hand --trace "files/simulate-trace.$name.csv"
  for kind in trace fig5 fig6; do
    add plot "plot-$kind.$name" plot "$kind" --problem "$f" $hand --out "files/plot-$kind.$name.svg"
  done
  # The map's default d_i axis is a factor 10 either side of the hand's: none for d_i = 0.
  yrange=""
  python3 -c "import json,sys; sys.exit(0 if json.load(open('$REPO/$f')).get('hand', {}).get('damping') == 0 else 1)" &&
    yrange="--y-range 1:1000"
  add plot "plot-map.$name" plot map --problem "$f" $hand $yrange --out "files/plot-map.$name.svg"
  # Figs. 9 and 10 sweep d_i: they refuse --hand-damping, and refuse a problem without a
  # hand (exit 2, "hand_damping is missing"): that refusal is compared too.
  [ -n "$hand" ] && hand="--hand-mass 2 --hand-stiffness 500"
  for kind in fig9 fig10; do
    add plot "plot-$kind.$name" plot "$kind" --problem "$f" $hand --out "files/plot-$kind.$name.svg"
  done
done
declare -A report # where the base binary's recommend JSON of each design file goes
for f in "${design_files[@]}"; do
  name=$(basename "$f" .json)
  if is_nonlinear "$f"; then
    # One small run gives the text (stdout) and the JSON report (--output).
    id="recommend-text-output.$name"
    add recommend "$id" recommend --problem "$f" --quiet --grid 3 --samples 5 --output "files/$id.json"
    report[$f]="files/$id.json"
  else
    add recommend "recommend-json.$name" recommend --problem "$f" --json --quiet
    report[$f]="out/recommend-json.$name.stdout"
    html=""
    [ "$name" = upper-stage-1500kg ] && html="--html files/recommend-text.$name.html"
    add recommend "recommend-text.$name" recommend --problem "$f" $html
  fi
done
if [ -e "$REPO/problems/paper-fig5.json" ]; then
  add sweep sweep-readme-1.paper-fig5 sweep --problem problems/paper-fig5.json --param all --scale --from 0.25 --to 10 --steps 40
  add sweep sweep-readme-2.paper-fig5 sweep --problem problems/paper-fig5.json --param mi --scale --from 1 --to 10 --steps 10 --json
  add sweep sweep-json-all.paper-fig5 sweep --problem problems/paper-fig5.json --param all --scale --from 0.25 --to 10 --steps 40 --json
fi
if [ -e "$REPO/problems/paper-fig9.json" ]; then
  add sweep sweep-readme-3.paper-fig9 sweep --problem problems/paper-fig9.json --param di --from 0 --to 100 --steps 11
  add sweep sweep-json-di.paper-fig9 sweep --problem problems/paper-fig9.json --param di --from 0 --to 100 --steps 51 --json
fi
if [ -e "$REPO/problems/paper-fig10.json" ]; then
  add sweep sweep-readme-4.paper-fig10 sweep --problem problems/paper-fig10.json --param di --from 0 --to 100 --steps 11 --csv
  add sweep sweep-json-di.paper-fig10 sweep --problem problems/paper-fig10.json --param di --from 0 --to 100 --steps 51 --json
fi
for h in problems/hertz-geometry.json problems-nonlinear/hertz-geometry.json; do
  if [ -e "$REPO/$h" ]; then
    add sweep sweep-text.hertz-geometry sweep --problem "$h" --param di --from 100 --to 1000 --steps 10
    add sweep sweep-json.hertz-geometry sweep --problem "$h" --param all --scale --from 0.5 --to 2 --steps 16 --json
  fi
done
run_ids "${ids[@]}"

# Phase 2: validate at the design the base binary recommended, and at a fixed design.
phase2=()
for f in "${design_files[@]}"; do
  name=$(basename "$f" .json)
  small=""
  is_nonlinear "$f" && small="--samples 20 --sweep-points 3"
  designs="fixed=2,50,500"
  rec=$(python3 -c "
import json, sys
r = json.load(open(sys.argv[1])).get('recommended')
if r: print(f\"{r['hand_mass']!r},{r['hand_damping']!r},{r['hand_stiffness']!r}\")
" "$WORK/base/${report[$f]}" 2>/dev/null)
  [ -n "$rec" ] && designs="recommended=$rec $designs"
  for nd in $designs; do
    which=${nd%%=*}
    for form in json text; do
      json=""
      [ "$form" = json ] && json="--json"
      id="validate-$form-$which.$name"
      phase2+=("$id")
      add validate "$id" validate --problem "$f" --design "${nd#*=}" $json --quiet $small
    done
  done
done
run_ids "${phase2[@]}"

echo
echo "seconds per part (both binaries):$(for p in simulate plot recommend validate sweep; do
  printf ' %s %d.%01d' "$p" $(( ${ms[$p]:-0} / 1000 )) $(( ${ms[$p]:-0} % 1000 / 100 ))
done)"
echo "$((n_same + n_diff)) commands: $n_same same, $n_diff differ"
[ "$n_diff" -eq 0 ]
