#!/usr/bin/env bash
# The ablation of neural-smc-vehicle (docs/src/results/ablation.md): the preset, then each option beyond the paper
# turned off alone, on rossler_real and circle_wind_real, with `neuroquad compare`. Prints one
# Markdown table (pos_rmse_m, pos_max_err_m, thrust_step_mean_n per scenario; "lost" for a run
# that did not complete) and leaves each compare folder under OUT.
#
#   bash examples/ablation/ablation.sh target/release/neuroquad [OUT]
set -euo pipefail
BIN=${1:?usage: ablation.sh path/to/neuroquad [OUT]}
OUT=${2:-out/ablation}
N=controller.neural_smc
# label|setting (empty: the preset itself)
CASES=(
  "neural-smc-vehicle|"
  "actuator_id off|$N.actuator_id.enabled=false"
  "imu_disturbance off (the learned terms)|$N.imu_disturbance.enabled=false"
  "incremental_moments off (the drift's model of the moments)|$N.incremental_moments.enabled=false"
  "correction_filter off (the translational correction unfiltered)|$N.correction_filter.enabled=false"
  "delay_compensation off|$N.delay_compensation.enabled=false"
  "lag_compensation off|$N.lag_compensation.enabled=false"
  "train_on_delivered off (imu_disturbance and incremental_moments, which need it, off too)|$N.train_on_delivered.enabled=false $N.imu_disturbance.enabled=false $N.incremental_moments.enabled=false"
  "reaching.rot = 0 (one-step reach)|$N.reaching.rot=0"
  "reaching.climb = 0 (one-step reach)|$N.reaching.climb=0"
  "rate_observer.gain = 1 (the gyro)|$N.rate_observer.gain=1"
  "rate-neuron weight filter q = 6e-6 (R/10)|$N.rate_training.q=6e-6"
  "rate-neuron weight filter q = 10, r = 1 (default)|$N.rate_training.q=10 $N.rate_training.r=1"
  "k1 = 0.8 (default; preset 0.795)|$N.k1=0.8"
  "speed_terms off|$N.speed_terms.enabled=false"
  "tilt_shaping.moving_target off|$N.tilt_shaping.moving_target=false"
)
echo "| variant | rossler_real rmse (m) | max (m) | thrust step (N) | circle_wind_real rmse (m) | max (m) | thrust step (N) |"
echo "| --- | --- | --- | --- | --- | --- | --- |"
i=0
for c in "${CASES[@]}"; do
  label=${c%%|*}
  sets=()
  for s in ${c#*|}; do sets+=(--set "$s"); done
  dir="$OUT/$i"
  "$BIN" compare rossler_real circle_wind_real --controller neural-smc-vehicle \
    --summaries-only --out "$dir" ${sets[@]+"${sets[@]}"} >/dev/null
  # comparison.csv: scenario,controller,completed,<metrics...>; pick three columns by name.
  row=$(awk -F, -v label="$label" '
    NR == 1 { for (k = 1; k <= NF; k++) col[$k] = k; next }
    {
      if ($col["completed"] == "true")
        cell[$1] = sprintf("%.4f | %.4f | %.3f", $col["pos_rmse_m"], $col["pos_max_err_m"], $col["thrust_step_mean_n"])
      else
        cell[$1] = "lost | - | -"
    }
    END { printf "| %s | %s | %s |\n", label, cell["rossler_real"], cell["circle_wind_real"] }
  ' "$dir/comparison.csv")
  echo "$row"
  i=$((i + 1))
done
