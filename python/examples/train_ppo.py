"""A short PPO training run on ``neuroquad/Track-v0`` with stable-baselines3 (if installed; not
run in CI: ``pip install stable-baselines3``).

The environments are stepped by the Rust batch (``neuroquad.gym.TrackVectorEnv``), adapted to
stable-baselines3's own ``VecEnv`` interface: SB3 resets a finished environment in the same
step and keeps the final observation in ``info["terminal_observation"]``, which is Gymnasium's
``SAME_STEP`` autoreset, so the adapter only renames things. Actions are collective thrust +
body rates through the inner rate loop (``action="rates"``), episodes 10 s (500 steps) of the
windy circle.

    python python/examples/train_ppo.py [TIMESTEPS]

After training, the policy flies one episode and its tracking error is printed next to the
SE(3) baseline's on the same scenario. A few hundred thousand steps give a policy that hovers
and follows the circle loosely; tracking to centimetres takes far more (and a tuned reward).
"""

import sys

import numpy as np

import neuroquad
import neuroquad.gym

try:
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecEnv
except ImportError:  # pragma: no cover - optional
    print("stable-baselines3 is not installed: pip install stable-baselines3")
    sys.exit(0)

TASK = dict(scenario="circle_wind", action="rates", max_steps=500)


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


def evaluate(model):
    env = neuroquad.gym.TrackEnv(**TASK)
    obs, _ = env.reset(seed=7)
    errors = []
    done = False
    while not done:
        action, _ = model.predict(obs, deterministic=True)
        obs, _, terminated, truncated, _ = env.step(action)
        errors.append(np.linalg.norm(obs[12:15]))
        done = terminated or truncated
    return float(np.sqrt(np.mean(np.square(errors)))), terminated


def main():
    steps = int(sys.argv[1]) if len(sys.argv) > 1 else 200_000
    env = RustVecEnv(64, seed=0, **TASK)
    model = PPO("MlpPolicy", env, n_steps=256, batch_size=4096, learning_rate=3e-4, gamma=0.99, verbose=1)
    model.learn(total_timesteps=steps)
    rmse, crashed = evaluate(model)
    se3 = neuroquad.run("circle_wind", controller="se3", set={"duration_s": 10, "settle_s": 0.0})
    print(f"PPO policy: position RMSE {rmse:.3f} m over 10 s{' (crashed)' if crashed else ''}; "
          f"se3: {se3.summary['pos_rmse_m']:.3f} m")


if __name__ == "__main__":
    main()
