"""A Monte-Carlo robustness sweep into pandas: drag coefficient and mean wind speed drawn per
run, two controllers flying every draw (common random numbers), summarised per controller and
per wind bin.

The sweep is `neuroquad sweep` (same seeds, same rows: `result.write(dir)` writes the CLI's
sweep.csv and sweep.json), flown in parallel in Rust with the interpreter released.

    python python/examples/sweep_pandas.py [RUNS]
"""

import sys

import pandas as pd

import neuroquad


def main():
    runs = int(sys.argv[1]) if len(sys.argv) > 1 else 40
    result = neuroquad.sweep(
        "circle_wind",
        runs,
        vary={"plant.cd": (0.01, 0.1), "wind.mean_speed_m_s": (0.0, 5.0)},
        controllers=["neural-smc", "se3"],
        set={"duration_s": 60},
        seed=1,
    )
    df = result.to_pandas()
    print(f"{len(df)} rows ({runs} runs x 2 controllers), {df['completed'].mean():.0%} completed\n")
    print(df.groupby("controller")["pos_rmse_m"].describe(percentiles=[0.5, 0.95]).round(4), "\n")
    df["wind"] = pd.cut(df["wind.mean_speed_m_s"], [0, 1, 2, 3, 4, 5])
    table = df.pivot_table(index="wind", columns="controller", values="pos_rmse_m", aggfunc="median", observed=True)
    print("median pos_rmse_m by mean wind speed (m/s):")
    print(table.round(4))
    # Replay the worst se3 run on its own: the row's seed and sampled values reproduce it.
    worst = df[df.controller == "se3"].sort_values("pos_rmse_m").iloc[-1]
    again = neuroquad.run(
        "circle_wind",
        controller="se3",
        seed=int(worst["seed"]),
        set={"duration_s": 60, "plant.cd": worst["plant.cd"], "wind.mean_speed_m_s": worst["wind.mean_speed_m_s"]},
    )
    print(f"\nreplayed run {int(worst['index'])}: pos_rmse_m {again.summary['pos_rmse_m']:.6f} "
          f"(sweep row: {worst['pos_rmse_m']:.6f})")


if __name__ == "__main__":
    main()
