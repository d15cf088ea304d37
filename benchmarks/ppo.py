"""stable-baselines3's PPO on `HopperEnv`: does a standard deep-RL agent learn to hop?

Trains PPO (an MLP policy, stable-baselines3's defaults but for a shorter rollout) on the
hop-to-hop environment on the reference engine, its observations normalised by
stable-baselines3's VecNormalize (the state's deviations from the gait, which decide the
hop, are a hundredth of its values; --raw trains on them as they are), then evaluates it
over 20 seeded episodes
of at most 200 hops beside random actions and the thesis's LQR (`reference_policy`):
mean hops survived, episodes survived whole, mean return.  Needs the optional extra
``slom_mj[rl]`` (stable-baselines3 and PyTorch), which CI does not install: without it this
prints one JSON object saying so and exits 0 (benchmarks/quick.py reports it as not run).

    python benchmarks/ppo.py [--timesteps 50000] [--seed 0] [--raw] [--quick]   -> one JSON object
"""
from __future__ import annotations

import argparse
import importlib.util
import json
import time

import numpy as np
from _flags import nonnegative_int, positive_int, quick_sets

EPISODES = 20
MAX_HOPS = 200


def evaluate(env, act, episodes: int = EPISODES) -> dict:
    """Mean hops, episodes survived whole (truncated at max_hops, not fallen) and mean return."""
    hops, survived, returns = [], 0, []
    for seed in range(1000, 1000 + episodes):
        obs, _ = env.reset(seed=seed)
        total, n = 0.0, 0
        while True:
            obs, r, terminated, truncated, _ = env.step(act(obs))
            total, n = total + r, n + 1
            if terminated or truncated:
                break
        hops.append(n)
        survived += bool(truncated and not terminated)
        returns.append(total)
    return dict(mean_hops=float(np.mean(hops)), survived=survived, episodes=episodes,
                mean_return=float(np.mean(returns)))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--timesteps", type=positive_int, default=50_000, help="PPO's training steps (hops)")
    ap.add_argument("--seed", type=nonnegative_int, default=0)
    ap.add_argument("--raw", action="store_true", help="no observation normalisation")
    ap.add_argument("--quick", action="store_true", help="2,048 steps and 5 episodes: does it run")
    args = ap.parse_args(argv)
    quick_sets(ap, args, "timesteps", argv=argv)
    if importlib.util.find_spec("stable_baselines3") is None:
        print(json.dumps(dict(benchmark="ppo", ran=False,
                              reason="stable-baselines3 is not installed: pip install 'slom_mj[rl]'")))
        return 0
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    from slom_mj.envs import HopperEnv
    timesteps = 2048 if args.quick else args.timesteps
    episodes = 5 if args.quick else EPISODES
    env = HopperEnv("reference", max_hops=MAX_HOPS)
    train_env = DummyVecEnv([lambda: HopperEnv("reference", max_hops=MAX_HOPS)])
    if not args.raw:
        train_env = VecNormalize(train_env, norm_obs=True, norm_reward=False)
    t0, c0 = time.perf_counter(), time.process_time()
    model = PPO("MlpPolicy", train_env, n_steps=1024, batch_size=64, seed=args.seed, verbose=0, device="cpu")
    model.learn(total_timesteps=timesteps)
    train_s, train_cpu_s = time.perf_counter() - t0, time.process_time() - c0

    def scaled(obs):     # the observation as the policy was trained on it
        return obs if args.raw else train_env.normalize_obs(np.asarray(obs, dtype=np.float32))
    rng = np.random.default_rng(args.seed)
    reference = env.reference_policy()
    out = dict(benchmark="ppo", ran=True, engine="reference", timesteps=timesteps, seed=args.seed,
               normalised=not args.raw,
               train_wall_s=round(train_s, 1), train_cpu_s=round(train_cpu_s, 1),
               ppo=evaluate(env, lambda obs: model.predict(scaled(obs), deterministic=True)[0], episodes),
               random=evaluate(env, lambda obs: rng.uniform(-1, 1, env.action_space.shape), episodes),
               reference_policy=evaluate(env, reference, episodes))
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    from slom_mj.program import script
    raise SystemExit(script(main))
