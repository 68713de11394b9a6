"""`fessim learn`: PPO or SAC (stable-baselines3, the `rl` extra) on FESCyclingVectorEnv, the batched
reduced plant; a policy file fessim runs without PyTorch; its evaluation on the OpenSim engine.

The out folder:
- `checkpoint/` (`model.zip`, `vec_normalize.pkl`, `state.json`): written every checkpoint_steps and
  when stopped (Ctrl-C, SIGTERM, SIGHUP); a rerun of the same command continues from it to --steps
  (the continuation draws other random numbers than an unstopped run would, so it is not bit for
  bit the same run); a different scenario, algorithm, seed or number of environments starts afresh;
- `learning_curve.csv` (one row per finished training episode: its return, length, the total steps
  when it ended, wall seconds) and `learning_curve.png`;
- `policy.npz` (fessim.envs.mlp_policy: the deterministic policy with its observation
  normalisation) and `policy.toml` (the training scenario, `[gym]` left out, on the OpenSim engine,
  with the policy as its controller through the windows it was trained through: `fessim run` and
  studies take it, and `--controller fessim.envs.policy:PolicyController` with its parameters);
- `evaluation/opensim/` and `evaluation/reduced/` (results folders of policy.toml on both engines)
  and `evaluation.json` (their metrics).

Hyperparameters: the scenario file's optional `[learn]` table over LEARN_DEFAULTS (per algorithm).
"""

from __future__ import annotations

import csv
import json
import os
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import numpy as np

from fessim.config.scenario import Scenario, ScenarioError, build_scenario
from fessim.core.stopping import Stopped, stop_signals_interrupt
from fessim.envs.mlp_policy import MLPPolicy
from fessim.envs.vector import FESCyclingVectorEnv

ALGORITHMS = ("ppo", "sac")
# Through QHG-PI's windows a constant u of 0.08 holds the crank near 217 deg/s and 0.12 near 331 deg/s
# (excitation): PPO starts its Gaussian's mean at initial_u and explores with e^log_std_init, not at u = 0
# (no stimulation) with PPO's default standard deviation of 1.
LEARN_DEFAULTS: dict[str, dict[str, Any]] = {
    "ppo": {"learning_rate": 3e-4, "n_steps": 256, "batch_size": 256, "n_epochs": 10, "gamma": 0.99,
            "gae_lambda": 0.95, "clip_range": 0.2, "ent_coef": 0.0, "net_arch": [64, 64], "log_std_init": -2.0,
            "initial_u": 0.1, "checkpoint_steps": 50_000},
    "sac": {"learning_rate": 3e-4, "buffer_size": 300_000, "batch_size": 256, "gamma": 0.99, "tau": 0.005,
            "learning_starts": 2_000, "train_freq": 1, "gradient_steps": 1, "net_arch": [64, 64],
            "initial_u": 0.1, "checkpoint_steps": 50_000},
}
CURVE_COLUMNS = ("episode", "timesteps", "return", "length", "wall_s")


@dataclass
class LearnResult:
    out: Path
    timesteps: int
    train_wall_s: float
    resumed_from: int
    evaluation: dict[str, dict[str, float]]


def learn_options(algorithm: str, table: dict | None) -> dict[str, Any]:
    """The algorithm's defaults with a scenario's [learn] table over them; ScenarioError naming an unknown key."""
    if algorithm not in ALGORITHMS:
        raise ScenarioError(f"--algorithm: one of {', '.join(ALGORITHMS)}, got {algorithm!r}")
    options = dict(LEARN_DEFAULTS[algorithm])
    for key, value in (table or {}).items():
        if key not in options:
            raise ScenarioError(f"scenario field 'learn.{key}': not a {algorithm} option; "
                                f"known: {', '.join(sorted(options))}")
        options[key] = value
    return options


def learn(scenario: Scenario, algorithm: str, steps: int, envs: int, seed: int, out: Path,
          options: dict | None = None, evaluate: bool = True,
          on_progress: Callable[[int, float | None], None] = lambda steps, mean_return: None) -> LearnResult:
    """Train, checkpointing into out/checkpoint and resuming from it; export, then evaluate (module docstring).

    on_progress(total steps so far, mean return of the last 10 episodes or None): after every step.
    """
    import torch
    from stable_baselines3 import PPO, SAC
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.vec_env import VecNormalize

    from fessim.envs.sb3 import SB3VecEnv

    torch.set_num_threads(1)  # small networks: threads cost more than they give, and the machine is shared
    options = learn_options(algorithm, options)
    if steps < 1 or envs < 1:
        raise ScenarioError("--steps and --envs must be at least 1")
    out.mkdir(parents=True, exist_ok=True)
    checkpoint = out / "checkpoint"
    identity = {"algorithm": algorithm, "scenario": scenario.to_dict(), "seed": seed, "envs": envs,
                "options": options}
    identity = json.loads(json.dumps(identity, default=str))
    state = _read_state(checkpoint)
    resume = state is not None and state["identity"] == identity
    venv = SB3VecEnv(num_envs=envs, scenario=scenario)
    if resume:
        normalize = VecNormalize.load(str(checkpoint / "vec_normalize.pkl"), venv)
        cls = PPO if algorithm == "ppo" else SAC
        model = cls.load(str(checkpoint / "model.zip"), env=normalize, device="cpu")
        done = int(state["timesteps"])
        curve = _read_curve(out / "learning_curve.csv")
        wall_before = float(state["train_wall_s"])
        cpu_before = float(state.get("train_cpu_s", 0.0))
    else:
        normalize = VecNormalize(venv, norm_obs=True, norm_reward=True, gamma=options["gamma"])
        model = _new_model(algorithm, normalize, options, seed)
        done, curve, wall_before, cpu_before = 0, [], 0.0, 0.0
        (out / "learning_curve.csv").unlink(missing_ok=True)
    venv.seed(seed + done)
    checkpoint_steps = int(options["checkpoint_steps"])
    started, cpu_started = time.perf_counter(), time.process_time()

    def save() -> None:
        checkpoint.mkdir(exist_ok=True)
        model.save(str(checkpoint / "model.zip.tmp"))
        os.replace(checkpoint / "model.zip.tmp.zip" if (checkpoint / "model.zip.tmp.zip").exists()
                   else checkpoint / "model.zip.tmp", checkpoint / "model.zip")
        normalize.save(str(checkpoint / "vec_normalize.pkl"))
        _write_curve(out / "learning_curve.csv", curve)
        _write_json(checkpoint / "state.json", {"identity": identity, "timesteps": int(model.num_timesteps),
                                                "train_wall_s": wall_before + time.perf_counter() - started,
                                                "train_cpu_s": cpu_before + time.process_time() - cpu_started})

    class Progress(BaseCallback):
        def __init__(self):
            super().__init__()
            self.last_saved = done

        def _on_step(self) -> bool:
            for info in self.locals.get("infos", ()):
                episode = info.get("episode")
                if episode:
                    curve.append((len(curve) + 1, int(self.model.num_timesteps), float(episode["r"]),
                                  int(episode["l"]), round(wall_before + time.perf_counter() - started, 2)))
            recent = [row[2] for row in curve[-10:]]
            on_progress(int(self.model.num_timesteps), float(np.mean(recent)) if recent else None)
            if self.model.num_timesteps - self.last_saved >= checkpoint_steps:
                save()
                self.last_saved = self.model.num_timesteps
            return True

    remaining = steps - done
    try:
        with stop_signals_interrupt():
            if remaining > 0:
                model.learn(total_timesteps=remaining, callback=Progress(), reset_num_timesteps=not resume,
                            progress_bar=False)
    except (KeyboardInterrupt, Stopped):
        save()
        raise
    save()
    train_wall_s = wall_before + time.perf_counter() - started
    _write_curve(out / "learning_curve.csv", curve)
    plot_curve(curve, out / "learning_curve.png", f"{algorithm.upper()} on the reduced plant, {envs} environments")
    probe = FESCyclingVectorEnv(1, scenario)
    info = {"algorithm": f"{algorithm.upper()} (stable-baselines3)", "timesteps": int(model.num_timesteps),
            "envs": envs, "seed": seed, "train_wall_s": round(train_wall_s, 1),
            "train_cpu_s": round(cpu_before + time.process_time() - cpu_started, 1),
            "final_mean_return": float(np.mean([row[2] for row in curve[-10:]])) if curve else None,
            "training_scenario": _training_summary(scenario)}
    export_policy(model, algorithm, normalize, probe, out / "policy.npz", info)
    policy_toml = out / "policy.toml"
    import tomli_w

    policy_toml.write_bytes(tomli_w.dumps(policy_scenario(out / "policy.npz", scenario)).encode())
    evaluation = evaluate_policy(policy_toml, out / "evaluation") if evaluate else {}
    if evaluation:
        _write_json(out / "evaluation.json", evaluation)
    venv.close()
    return LearnResult(out, int(model.num_timesteps), train_wall_s, done if resume else 0, evaluation)


def _new_model(algorithm: str, env, options: dict, seed: int):
    import torch
    from stable_baselines3 import PPO, SAC

    if algorithm == "ppo":
        model = PPO("MlpPolicy", env, learning_rate=options["learning_rate"], n_steps=options["n_steps"],
                    batch_size=options["batch_size"], n_epochs=options["n_epochs"], gamma=options["gamma"],
                    gae_lambda=options["gae_lambda"], clip_range=options["clip_range"], ent_coef=options["ent_coef"],
                    seed=seed, verbose=0, device="cpu",
                    policy_kwargs={"log_std_init": options["log_std_init"], "net_arch": list(options["net_arch"])})
        with torch.no_grad():  # start from a constant command that turns the crank, not from u = 0
            model.policy.action_net.bias.fill_(options["initial_u"])
        return model
    model = SAC("MlpPolicy", env, learning_rate=options["learning_rate"], buffer_size=options["buffer_size"],
                batch_size=options["batch_size"], gamma=options["gamma"], tau=options["tau"],
                learning_starts=options["learning_starts"], train_freq=options["train_freq"],
                gradient_steps=options["gradient_steps"], seed=seed, verbose=0, device="cpu",
                policy_kwargs={"net_arch": list(options["net_arch"])})
    low, high = env.action_space.low, env.action_space.high
    with torch.no_grad():  # tanh(bias) scaled to the bounds: the mean command initial_u
        target = 2 * (options["initial_u"] - low) / (high - low) - 1
        model.actor.mu.bias.copy_(torch.as_tensor(np.arctanh(np.clip(target, -0.99, 0.99)), dtype=torch.float32))
    return model


def export_policy(model, algorithm: str, normalize, probe: FESCyclingVectorEnv, path: Path, info: dict) -> None:
    """The trained actor's deterministic action as an MLPPolicy file: PPO's Gaussian mean (clipped to the
    bounds), SAC's tanh-squashed mean scaled to them."""
    as_numpy = lambda tensor: tensor.detach().cpu().numpy().astype(np.float64)  # noqa: E731
    if algorithm == "ppo":
        hidden = [layer for layer in model.policy.mlp_extractor.policy_net if hasattr(layer, "weight")]
        layers, activation, output = [*hidden, model.policy.action_net], "tanh", "linear"
    else:
        hidden = [layer for layer in model.actor.latent_pi if hasattr(layer, "weight")]
        layers, activation, output = [*hidden, model.actor.mu], "relu", "tanh"
    MLPPolicy([as_numpy(layer.weight) for layer in layers], [as_numpy(layer.bias) for layer in layers], activation,
              "cycling", probe.gym_spec.action, probe.observation_names, probe.action_names,
              probe.single_action_space.low.astype(np.float64), probe.single_action_space.high.astype(np.float64),
              normalize.obs_rms.mean.astype(np.float64), normalize.obs_rms.var.astype(np.float64),
              float(normalize.clip_obs), info, output=output).save(path)


def policy_scenario(policy_path: Path, scenario: Scenario, engine: str = "opensim") -> dict:
    """The training scenario with the policy as its controller, through the windows it was trained with."""
    resolved = scenario.to_dict()
    data = {key: value for key, value in resolved.items() if key != "gym"}
    data["simulation"] = {**data["simulation"], "engine": engine}
    data["controller"] = {"name": "fessim.envs.policy:PolicyController",
                          "parameters": {"policy": str(Path(policy_path).resolve())},
                          "windows_deg": resolved["controller"]["windows_deg"],
                          "opposing_gain": resolved["controller"]["opposing_gain"],
                          "opposing_groups": resolved["controller"]["opposing_groups"]}
    return data


def evaluate_policy(policy_toml: Path, folder: Path, engines=("reduced", "opensim")) -> dict[str, dict[str, float]]:
    """policy.toml run on each engine into folder/<engine>; its metrics by engine."""
    from fessim.core.documents import read_toml
    from fessim.sim.loop import simulate

    data = read_toml(policy_toml)
    results = {}
    for engine in engines:
        scenario = build_scenario({**data, "simulation": {**data.get("simulation", {}), "engine": engine}})
        run = simulate(scenario, out_dir=folder / engine)
        results[engine] = {"status": run.status, **{k: v for k, v in run.metrics.items()
                                                    if isinstance(v, (int, float))}}
    return results


def plot_curve(curve: list[tuple], path: Path, title: str) -> None:
    """Return per training episode against steps, with its moving mean over 10 episodes."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, axis = plt.subplots(figsize=(7, 3.5))
    if curve:
        steps = np.array([row[1] for row in curve])
        returns = np.array([row[2] for row in curve])
        axis.plot(steps, returns, ".", alpha=0.35, label="episode")
        window = min(10, len(returns))
        mean = np.convolve(returns, np.ones(window) / window, mode="valid")
        axis.plot(steps[window - 1:], mean, "-", label=f"mean of {window}")
        axis.legend()
    axis.set_xlabel("environment steps")
    axis.set_ylabel("episode return")
    axis.set_title(title)
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    plt.close(figure)


def _training_summary(scenario: Scenario) -> dict:
    """What a policy file records of its training scenario: the drive and the windows it was trained through."""
    controller = scenario.to_dict()["controller"]
    return {"stimulation_model": scenario.stimulation_model, "controller": controller["name"],
            "windows_deg": controller["windows_deg"], "opposing_gain": controller["opposing_gain"],
            "opposing_groups": controller["opposing_groups"], "duration_s": scenario.duration_s}


def _read_state(checkpoint: Path) -> dict | None:
    try:
        state = json.loads((checkpoint / "state.json").read_text())
    except (OSError, ValueError):
        return None
    return state if (checkpoint / "model.zip").exists() and (checkpoint / "vec_normalize.pkl").exists() else None


def _read_curve(path: Path) -> list[tuple]:
    if not path.exists():
        return []
    with open(path, newline="") as file:
        return [(int(r["episode"]), int(r["timesteps"]), float(r["return"]), int(r["length"]), float(r["wall_s"]))
                for r in csv.DictReader(file)]


def _write_curve(path: Path, curve: list[tuple]) -> None:
    temporary = path.with_suffix(".tmp")
    with open(temporary, "w", newline="") as file:
        writer = csv.writer(file)
        writer.writerow(CURVE_COLUMNS)
        writer.writerows(curve)
    os.replace(temporary, path)


def _write_json(path: Path, data: dict) -> None:
    temporary = path.with_suffix(".tmp")
    temporary.write_text(json.dumps(data, indent=2, default=str))
    os.replace(temporary, path)
