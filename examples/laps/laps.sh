#!/usr/bin/env bash
# The per-lap table of docs/src/results/laps.md: circle_fast flown by every controller
# (the neural family with the scenario's lap learner), then the default and the paper's law
# without the lap learner, the default without the speed terms too, and se3-tuned carrying the
# same lap learner.
#   bash examples/laps/laps.sh target/release/neuroquad [OUT]
set -euo pipefail
BIN=${1:?usage: laps.sh NEUROQUAD [OUT]}
OUT=${2:-out/laps}
N=controller.neural_smc
"$BIN" compare circle_fast --summaries-only --out "$OUT/all" >/dev/null
"$BIN" compare circle_fast --controller neural-smc-vehicle --controller neural-smc --summaries-only \
  --out "$OUT/no_repeat" --set $N.lap_learner.enabled=false >/dev/null
"$BIN" compare circle_fast --controller neural-smc-vehicle --summaries-only --out "$OUT/no_speed" \
  --set $N.lap_learner.enabled=false --set $N.speed_terms.enabled=false >/dev/null
"$BIN" compare circle_fast --controller se3-tuned --summaries-only --out "$OUT/se3_repeat" \
  --set controller.se3_tuned.lap_learner.enabled=true --set controller.se3_tuned.lap_learner.period_s=3.6 >/dev/null
# One row per run: the ten laps in mm and last / first.
row() {
  awk -F, -v suffix="$2" '
    NR == 1 { for (k = 1; k <= NF; k++) col[$k] = k; next }
    {
      line = "| " $col["controller"] suffix " |"
      for (i = 0; i < 10; i++) { l[i] = 1000 * $col["lap_rmse_m[" i "]"]; line = line sprintf(" %.2f |", l[i]) }
      printf "%s %.2f |\n", line, l[9] / l[0]
    }' "$1"
}
echo "| controller | lap 1 | lap 2 | lap 3 | lap 4 | lap 5 | lap 6 | lap 7 | lap 8 | lap 9 | lap 10 | last / first |"
echo "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"
row "$OUT/all/comparison.csv" ""
row "$OUT/no_repeat/comparison.csv" ", lap learner off"
row "$OUT/no_speed/comparison.csv" ", lap learner and speed terms off"
row "$OUT/se3_repeat/comparison.csv" " with the lap learner"
