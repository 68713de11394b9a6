"""A short PPO baseline on FESCycling-v0, then the learned policy beside qhg-pi on the same scenario.

Needs the `rl` extra (stable-baselines3 and PyTorch): pip install ".[rl]"

    python examples/train_ppo.py [--timesteps 10240] [--envs 2] [--initial-u 0.1] [--out runs/ppo]

Trains on the default cycling scenario (30 s, 200 then 300 deg/s) with one command u through
QHG-PI's FSC windows (and its opposing-quadriceps and -gluteus braking), the thesis's velocity
error and stimulation as reward, observations and rewards normalised by VecNormalize, the
untrained policy's mean command set to --initial-u so that its first episodes pedal. Writes to
--out: `policy.npz` (the deterministic policy with its observation normalisation, which fessim
runs without PyTorch), `ppo.toml` (the default scenario with that policy as its controller and
QHG-PI's windows: `fessim run runs/ppo/ppo.toml` and studies and tuning use it),
`learning_curve.csv` (return per training episode), `sb3_model.zip` and `vec_normalize.pkl` (for
more training), and prints the learning curve and the section 5.3 metrics beside qhg-pi's.
"""

from __future__ import annotations

import argparse
import csv
import time
from pathlib import Path

import numpy as np
import tomli_w
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import SubprocVecEnv, VecNormalize

import fessim
from fessim.envs.env import FESCyclingEnv
from fessim.envs.mlp_policy import MLPPolicy

TRAINING_SCENARIO = {"controller": {"name": "qhg-pi"}}  # otherwise the default: 30 s, step 200 -> 300 deg/s
METRICS = ("rise_time_s", "overshoot_deg_s", "t1_mean_velocity_deg_s", "t1_rmse_deg_s", "t2_mean_velocity_deg_s",
           "t2_rmse_deg_s", "stim_mean_Q", "stim_mean_H", "stim_mean_G", "t1_metabolic_rate_w_kg")


def export(model: PPO, normalize: VecNormalize, env: FESCyclingEnv, path: Path, info: dict) -> None:
    """The PPO actor's deterministic action (the Gaussian's mean) as an MLPPolicy file."""
    hidden = [layer for layer in model.policy.mlp_extractor.policy_net if hasattr(layer, "weight")]
    layers = [*hidden, model.policy.action_net]
    as_numpy = lambda tensor: tensor.detach().cpu().numpy().astype(np.float64)  # noqa: E731
    MLPPolicy([as_numpy(layer.weight) for layer in layers], [as_numpy(layer.bias) for layer in layers], "tanh",
              "cycling", env.gym_spec.action, env.observation_names, env.action_names,
              env.action_space.low.astype(np.float64), env.action_space.high.astype(np.float64),
              normalize.obs_rms.mean.astype(np.float64), normalize.obs_rms.var.astype(np.float64),
              float(normalize.clip_obs), info).save(path)


def policy_scenario(policy_path: Path, env: FESCyclingEnv) -> dict:
    """The training scenario with the policy as controller, through the windows it was trained with."""
    resolved = env.scenario.to_dict()
    data = {key: value for key, value in resolved.items() if key != "gym"}
    data["controller"] = {"name": "fessim.envs.policy:PolicyController",
                          "parameters": {"policy": str(policy_path.resolve())},
                          "windows_deg": resolved["controller"]["windows_deg"],
                          "opposing_gain": resolved["controller"]["opposing_gain"],
                          "opposing_groups": resolved["controller"]["opposing_groups"]}
    return data


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--timesteps", type=int, default=10240)
    parser.add_argument("--envs", type=int, default=2)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--initial-u", type=float, default=0.1,
                        help="the untrained policy's mean command (a PPO policy starts at 0: no stimulation)")
    parser.add_argument("--out", type=Path, default=Path("runs/ppo"))
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)

    vector = make_vec_env(FESCyclingEnv, n_envs=args.envs, seed=args.seed, vec_env_cls=SubprocVecEnv,
                          env_kwargs={"scenario": TRAINING_SCENARIO})
    normalize = VecNormalize(vector, norm_obs=True, norm_reward=True, gamma=0.99)
    # Through QHG-PI's windows a constant u of 0.08 holds the crank near 217 deg/s and 0.12 near
    # 331 deg/s (6 s runs of fessim.controllers.constant:ConstantLevel): the policy starts at
    # --initial-u and explores with a standard deviation of e^-2.5 = 0.08, not PPO's default 1.
    model = PPO("MlpPolicy", normalize, n_steps=256, batch_size=128, n_epochs=10, learning_rate=3e-4,
                gamma=0.99, gae_lambda=0.95, seed=args.seed, verbose=0,
                policy_kwargs={"log_std_init": -2.5, "net_arch": [64, 64]})
    with torch.no_grad():  # start from a constant command that turns the crank, not from u = 0
        model.policy.action_net.bias.fill_(args.initial_u)
    started = time.perf_counter()
    model.learn(total_timesteps=args.timesteps)
    train_s = time.perf_counter() - started
    normalize.close()

    # the last 100 training episodes' returns (make_vec_env's Monitor: before normalisation), in order
    curve = [(i + 1, float(episode["r"]), int(episode["l"])) for i, episode in enumerate(model.ep_info_buffer)]
    with open(args.out / "learning_curve.csv", "w", newline="") as file:
        writer = csv.writer(file)
        writer.writerow(["episode", "return", "steps"])
        writer.writerows(curve)
    env = FESCyclingEnv(TRAINING_SCENARIO)
    export(model, normalize, env, args.out / "policy.npz",
           {"algorithm": "PPO (stable-baselines3)", "timesteps": args.timesteps, "train_wall_s": train_s})
    model.save(args.out / "sb3_model.zip")
    normalize.save(args.out / "vec_normalize.pkl")  # with sb3_model.zip, for more training
    exported = MLPPolicy.load(args.out / "policy.npz")
    probe = np.array([env.observation_space.sample() for _ in range(100)])
    trained, _ = model.predict(normalize.normalize_obs(probe), deterministic=True)
    gap = np.abs(np.array([exported(x) for x in probe]) - trained).max()
    print(f"exported policy against PyTorch's on 100 observations: at most {gap:.1e} apart")
    scenario = policy_scenario(args.out / "policy.npz", env)
    (args.out / "ppo.toml").write_bytes(tomli_w.dumps(scenario).encode())

    print(f"PPO: {args.timesteps} steps on {args.envs} environments in {train_s:.0f} s wall")
    print("episode  return   (reward per training episode, 30 s each)")
    for episode, total, _ in curve:
        print(f"{episode:7d}  {total:8.1f}")
    runs = {"ppo": fessim.simulate(fessim.build_scenario(scenario), out_dir=args.out / "run-ppo"),
            "qhg-pi": fessim.simulate(fessim.build_scenario(TRAINING_SCENARIO), out_dir=args.out / "run-qhg-pi")}
    print(f"\n{'metric':26s}" + "".join(f"{name:>10s}" for name in runs))
    for metric in METRICS:
        print(f"{metric:26s}" + "".join(f"{run.metrics.get(metric, float('nan')):10.3f}" for run in runs.values()))


if __name__ == "__main__":
    main()
