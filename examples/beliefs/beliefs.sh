#!/usr/bin/env bash
# The belief table of docs/src/results/beliefs.md: CONTROLLER on
# rossler_real and circle_wind_real (truth: 0.05 s rotor lag, one period of delay) believing
# the truth, each error alone (tau 0.03 / 0.07 s, delay 0 / 2) and the four joint corners.
# One Markdown row per belief: pos_rmse / max error, thrust_step_mean_n per scenario.
#   bash examples/beliefs/beliefs.sh target/release/neuroquad CONTROLLER [OUT]
set -euo pipefail
BIN=${1:?usage: beliefs.sh NEUROQUAD CONTROLLER [OUT]}
C=${2:?usage: beliefs.sh NEUROQUAD CONTROLLER [OUT]}
OUT=${3:-out/beliefs/$C}
M=controller.model
CASES=(
  "as true (0.05 s, 1)|"
  "tau 0.03 s|$M.actuator_time_constant_s=0.03"
  "tau 0.07 s|$M.actuator_time_constant_s=0.07"
  "delay 0|$M.delay_steps=0"
  "delay 2|$M.delay_steps=2"
  "tau 0.03 s, delay 0|$M.actuator_time_constant_s=0.03 $M.delay_steps=0"
  "tau 0.03 s, delay 2|$M.actuator_time_constant_s=0.03 $M.delay_steps=2"
  "tau 0.07 s, delay 0|$M.actuator_time_constant_s=0.07 $M.delay_steps=0"
  "tau 0.07 s, delay 2|$M.actuator_time_constant_s=0.07 $M.delay_steps=2"
)
echo "| belief | rossler_real | circle_wind_real |"
echo "| --- | --- | --- |"
i=0
for c in "${CASES[@]}"; do
  label=${c%%|*}
  sets=()
  for s in ${c#*|}; do sets+=(--set "$s"); done
  dir="$OUT/$i"
  "$BIN" compare rossler_real circle_wind_real --controller "$C" --summaries-only --out "$dir" \
    ${sets[@]+"${sets[@]}"} >/dev/null 2>&1
  awk -F, -v label="$label" '
    NR == 1 { for (k = 1; k <= NF; k++) col[$k] = k; next }
    {
      if ($col["completed"] == "true")
        cell[$1] = sprintf("%.1f / %.1f mm, %.3f N", 1000 * $col["pos_rmse_m"], 1000 * $col["pos_max_err_m"], $col["thrust_step_mean_n"])
      else
        cell[$1] = "lost"
    }
    END { printf "| %s | %s | %s |\n", label, cell["rossler_real"], cell["circle_wind_real"] }' "$dir/comparison.csv"
  i=$((i + 1))
done
