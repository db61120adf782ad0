"""PPO on ``neuroquad/Track-v0`` with stable-baselines3, with a learning curve and an evaluation.

    pip install stable-baselines3          # (torch comes with it; not needed by neuroquad)
    python python/examples/train_ppo.py --minutes 10 --out ppo-run

The task is the ``learn`` preset on the windy circle (``circle_wind``): bounded body-frame
observations, collective thrust + body-rate actions, 2 per step survived minus the error,
termination at 1 m or 60 deg, 500-step (10 s) episodes from random starts (see
``neuroquad.gym``). The environments are stepped by the Rust batch
(``neuroquad.gym.TrackVectorEnv``), adapted to stable-baselines3's ``VecEnv``: SB3 resets a
finished environment in the same step and keeps the final observation in
``info["terminal_observation"]``, which is Gymnasium's ``SAME_STEP`` autoreset, so the adapter
only renames things; ``VecMonitor`` records every episode.

Training stops after ``--steps`` environment steps or ``--minutes`` of wall time, whichever
comes first. The folder ``--out`` (made new; an existing one is refused) then holds
``monitor.csv`` (every episode: return, length, time), ``curve.csv`` (after each rollout: steps,
wall and CPU seconds, mean return and length of the last 100 episodes), ``curve.png`` if
matplotlib is installed, ``model.zip`` and ``eval.json``: the deterministic policy flown on 10
episodes of the same task (seeds 1000-1009), each with whether it completed the 500 steps and
its position RMSE, beside the built-in controllers on the scenario's first 10 s, and what it ran
on (versions, CPU, load, date, commit). ``python python/examples/ppo_page.py OUT --page
docs/src/results/ppo.md`` writes the book's PPO page from that folder.
"""

import argparse
import csv
import json
import os
import pathlib
import platform
import subprocess
import sys
import time

import numpy as np

import neuroquad
import neuroquad.gym

try:
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.vec_env import VecEnv, VecMonitor
except ImportError:  # pragma: no cover - optional
    print("stable-baselines3 is not installed: pip install stable-baselines3")
    sys.exit(0)

SCENARIO = "circle_wind"
EVAL_SEEDS = range(1000, 1010)

# The example's hyperparameters (the measured result in the docs uses exactly these).
NUM_ENVS = 64
PPO_ARGS = dict(
    n_steps=256,
    batch_size=4096,
    n_epochs=10,
    learning_rate=3e-4,
    gamma=0.99,
    gae_lambda=0.95,
    clip_range=0.2,
    policy_kwargs=dict(log_std_init=-1.0, net_arch=[64, 64]),
)
# One thread for torch: on a machine whose cores are busy, spinning intra-op threads cost more
# than they give to a network this small.
TORCH_THREADS = 1


class RustVecEnv(VecEnv):
    """stable-baselines3's VecEnv over the Rust batch (SAME_STEP autoreset)."""

    def __init__(self, num_envs, seed=0, **task):
        self.batch = neuroquad.gym.TrackVectorEnv(num_envs, autoreset_mode="same_step", **task)
        super().__init__(num_envs, self.batch.single_observation_space, self.batch.single_action_space)
        self._seed = seed
        self._actions = None

    def reset(self):
        obs, _ = self.batch.reset(seed=self._seed)
        self._seed = None  # later resets continue each environment's seed stream
        return obs

    def step_async(self, actions):
        self._actions = np.asarray(actions, dtype=np.float32)

    def step_wait(self):
        obs, rewards, terminated, truncated, info = self.batch.step(self._actions)
        dones = terminated | truncated
        infos = [{} for _ in range(self.num_envs)]
        for i in np.flatnonzero(dones):
            infos[i]["terminal_observation"] = info["final_obs"][i]
            infos[i]["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
        return obs, rewards.astype(np.float32), dones, infos

    def close(self):
        pass

    def get_attr(self, attr_name, indices=None):
        return [getattr(self.batch, attr_name)] * len(self._indices(indices))

    def set_attr(self, attr_name, value, indices=None):
        raise NotImplementedError("the Rust batch has no per-environment attributes")

    def env_method(self, method_name, *args, indices=None, **kwargs):
        raise NotImplementedError("the Rust batch has no per-environment methods")

    def env_is_wrapped(self, wrapper_class, indices=None):
        return [False] * len(self._indices(indices))

    def _indices(self, indices):
        if indices is None:
            return range(self.num_envs)
        return [indices] if isinstance(indices, int) else indices


class Curve(BaseCallback):
    """After each rollout: one row of the learning curve; stops at the wall-clock budget."""

    def __init__(self, path, seconds):
        super().__init__()
        self.path, self.seconds = path, seconds
        self.t0 = self.c0 = None
        self.rows = []

    def _on_training_start(self):
        self.t0, self.c0 = time.perf_counter(), time.process_time()

    def _on_step(self):
        return time.perf_counter() - self.t0 < self.seconds

    def _on_rollout_end(self):
        eps = list(self.model.ep_info_buffer)
        row = dict(
            steps=self.num_timesteps,
            wall_s=round(time.perf_counter() - self.t0, 2),
            cpu_s=round(time.process_time() - self.c0, 2),
            mean_return=round(float(np.mean([e["r"] for e in eps])), 3) if eps else float("nan"),
            mean_length=round(float(np.mean([e["l"] for e in eps])), 1) if eps else float("nan"),
        )
        self.rows.append(row)
        with open(self.path, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(row))
            w.writeheader()
            w.writerows(self.rows)
        print(f"{row['steps']:>9,} steps {row['wall_s']:>7.0f} s  return {row['mean_return']:8.1f}  "
              f"length {row['mean_length']:6.1f}", flush=True)


def evaluate(model, task):
    """Fly the deterministic policy on 10 episodes: completed, position RMSE (true state)."""
    env = neuroquad.gym.TrackEnv(SCENARIO, **task)
    rows = []
    for seed in EVAL_SEEDS:
        obs, _ = env.reset(seed=seed)
        errors, done, terminated = [], False, False
        while not done:
            action, _ = model.predict(obs, deterministic=True)
            obs, _, terminated, truncated, info = env.step(action)
            errors.append(info["position_error_m"])
            done = terminated or truncated
        rows.append(dict(seed=seed, completed=not terminated, steps=len(errors),
                         pos_rmse_m=float(np.sqrt(np.mean(np.square(errors))))))
    return rows


def controllers_on_first_10_s():
    out = {}
    for name in ("se3-tuned", "neural-smc-vehicle"):
        r = neuroquad.run(SCENARIO, controller=name, set={"duration_s": 10.0, "settle_s": 0.0})
        out[name] = r.summary["pos_rmse_m"]
    return out


def machine():
    """What the run ran on: the CPU's name, the load average at the start."""
    cpu = None
    try:
        with open("/proc/cpuinfo") as f:
            cpu = next((line.split(":", 1)[1].strip() for line in f
                        if line.startswith("model name")), None)
    except OSError:
        pass
    load = [round(x, 2) for x in os.getloadavg()] if hasattr(os, "getloadavg") else None
    return dict(cpu=cpu or platform.processor() or platform.machine(), load_average=load)


def commit():
    try:
        return subprocess.run(["git", "rev-parse", "--short=12", "HEAD"], capture_output=True,
                              text=True, check=True).stdout.strip() or None
    except (OSError, subprocess.CalledProcessError):
        return None


def plot(rows, path):
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return
    fig, ax = plt.subplots(figsize=(6, 3.5))
    ax.plot([r["steps"] for r in rows], [r["mean_return"] for r in rows])
    ax.set_xlabel("environment steps")
    ax.set_ylabel("mean episode return (last 100)")
    ax.set_title(f"PPO on neuroquad/Track-v0 ({SCENARIO})")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=100)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=50_000_000, help="most environment steps")
    ap.add_argument("--minutes", type=float, default=10.0, help="most wall-clock minutes of training")
    ap.add_argument("--out", default="ppo-run", help="a new folder for the results")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    out = pathlib.Path(args.out)
    if out.exists():
        sys.exit(f"--out: {out} exists; give a new folder (nothing is overwritten)")
    out.mkdir(parents=True)

    import stable_baselines3
    import torch

    torch.set_num_threads(TORCH_THREADS)
    started = dict(machine=machine(), date=time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()))
    task = {}
    env = VecMonitor(RustVecEnv(NUM_ENVS, seed=args.seed, scenario=SCENARIO, **task),
                     filename=str(out / "monitor.csv"))
    model = PPO("MlpPolicy", env, seed=args.seed, verbose=0, **PPO_ARGS)
    curve = Curve(out / "curve.csv", args.minutes * 60.0)
    wall0, cpu0 = time.perf_counter(), time.process_time()
    model.learn(total_timesteps=args.steps, callback=curve)
    wall, cpu = time.perf_counter() - wall0, time.process_time() - cpu0
    model.save(out / "model.zip")
    plot(curve.rows, out / "curve.png")

    rows = evaluate(model, task)
    done = sum(r["completed"] for r in rows)
    rmse = [r["pos_rmse_m"] for r in rows]
    baselines = controllers_on_first_10_s()
    result = dict(
        scenario=SCENARIO, num_envs=NUM_ENVS, ppo=PPO_ARGS, steps=model.num_timesteps,
        wall_s=round(wall, 1), cpu_s=round(cpu, 1), cores=os.cpu_count(),
        cpu_share=round(cpu / wall, 2), episodes=rows, completed=done,
        pos_rmse_m_mean=float(np.mean(rmse)), pos_rmse_m_max=float(np.max(rmse)),
        controllers_first_10_s=baselines, seed=args.seed, minutes=args.minutes,
        torch_threads=TORCH_THREADS, max_episode_steps=neuroquad.gym.MAX_EPISODE_STEPS,
        commit=commit(), **started,
        versions=dict(python=platform.python_version(), stable_baselines3=stable_baselines3.__version__,
                      torch=torch.__version__, numpy=np.__version__,
                      neuroquad=getattr(neuroquad, "__version__", None)),
    )
    (out / "eval.json").write_text(json.dumps(result, indent=2, default=str) + "\n")
    print(f"trained {model.num_timesteps:,} steps in {wall:.0f} s wall, {cpu:.0f} s CPU "
          f"({cpu / wall:.2f} of {os.cpu_count()} cores)")
    print(f"PPO policy: {done}/10 episodes completed, position RMSE mean {np.mean(rmse):.3f} m, "
          f"max {np.max(rmse):.3f} m")
    print("controllers on the scenario's first 10 s: "
          + ", ".join(f"{k} {v:.3f} m" for k, v in baselines.items()))


if __name__ == "__main__":
    main()
