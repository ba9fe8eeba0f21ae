#!/usr/bin/env bash
# Every output of every command on the bundled files, into one folder, so that a refactoring can
# be shown to change nothing:
#
#   scripts/outputs.sh /tmp/before          # on the old commit
#   scripts/outputs.sh /tmp/after           # on the new one
#   diff -r /tmp/before /tmp/after          # no output: byte-identical
#
# Each command's files go to DEST/<name>/ and what it printed to DEST/<name>.txt (stdout and
# stderr, then its exit code). Absolute paths are avoided (every path is relative to the
# repository) so that two checkouts give the same bytes. The tiltgain used is
# .venv/bin/tiltgain, or $TILTGAIN.
set -uo pipefail
cd "$(dirname "$0")/.."
tiltgain=${TILTGAIN:-.venv/bin/tiltgain}
dest=${1:?usage: scripts/outputs.sh DEST}
mkdir -p "$dest"
export CI=1
rel=$(realpath --relative-to=. "$dest")

run() {
  local name=$1
  shift
  { "$tiltgain" "$@"; echo "exit $?"; } >"$dest/$name.txt" 2>&1
}

run validate validate configs/clever.yaml
run validate-paper validate configs/clever-paper.yaml
run show show configs/clever.yaml
run show-paper show configs/clever-paper.yaml
run sweep sweep configs/clever.yaml --out "$rel/sweep"
run sweep-all sweep configs/clever.yaml --format csv,h,json,c,dcm,cdfx,a2l --no-plots --out "$rel/sweep-all"
run sweep-mat sweep configs/clever.yaml --format mat --no-plots --out "$rel/sweep-mat"
run sweep-paper sweep configs/clever-paper.yaml --out "$rel/sweep-paper"
run sweep-least-rise sweep configs/clever.yaml --infeasible least-rise --no-plots --out "$rel/sweep-least-rise"
run sweep-monotone sweep configs/clever.yaml --criterion monotone --no-plots --out "$rel/sweep-monotone"
run sweep-below sweep configs/clever.yaml --criterion below-demand --no-plots --out "$rel/sweep-below"
run sweep-fine sweep configs/clever.yaml --speeds 18:31:1 --no-plots --out "$rel/sweep-fine"
run sweep-full sweep configs/clever.yaml --actuator full --no-plots --out "$rel/sweep-full"
run sweep-refine sweep configs/clever.yaml --criterion monotone --speeds 30,120 --refine --format csv,h,json,c,dcm,cdfx,a2l --no-plots --out "$rel/sweep-refine"
run sweep-robust sweep configs/clever.yaml --robust configs/studies/clever-spread.yaml --no-plots --out "$rel/sweep-robust"
run bode bode configs/clever.yaml --speed 30 --gain 0 --gain 0.2 --gain 0.4 --out "$rel/bode"
run bode-default bode configs/clever.yaml --speed 60 --out "$rel/bode-default"
run bode-mat bode configs/clever.yaml --speed 30 --gain 0 --gain 0.4 --format csv,mat --no-plots --out "$rel/bode-mat"
run simulate simulate configs/clever.yaml configs/manoeuvres/figure-of-eight.yaml --speed 30 --schedule "$rel/sweep/schedule.csv" --gain 0 --out "$rel/simulate"
for m in configs/manoeuvres/*.yaml; do
  name=$(basename "$m" .yaml)
  run "simulate-$name" simulate configs/clever.yaml "$m" --speed 30 --gain 0 --gain 0.4 --no-plots --out "$rel/simulate-$name"
done
run compare-models compare-models configs/clever.yaml --out "$rel/compare-models"
run compare compare configs/clever.yaml configs/variants/*.yaml --out "$rel/compare"
run check check configs/clever.yaml --against tables/clever
run check-paper check configs/clever-paper.yaml --against tables/clever-paper
run check-refine check configs/clever.yaml --criterion monotone --speeds 30,120 --against "$rel/sweep-refine"
run check-tolerance check configs/clever.yaml --against tables/clever --tolerance
run sensitivity sensitivity configs/clever.yaml --out "$rel/sensitivity"
run study study configs/studies/clever-spread.yaml --jobs 1 --out "$rel/study"
# the folder's own path, as printed and as recorded (simulate --schedule), made independent of
# where DEST is
grep -rlF -- "$rel/" "$dest" | while read -r f; do sed -i "s#$rel/#DEST/#g" "$f"; done
echo "wrote $dest"
