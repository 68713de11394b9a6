"""Fuzz fessim's inputs and count how each class of bad input ends (issue 12's table).

    python bench/fuzz_inputs.py                      # 500 scenario + 200 study documents, 30 CLI files, every bad flag
    python bench/fuzz_inputs.py --cli 0 --flags 0    # the documents only (seconds)

Outcomes:
    accepted     the input is valid and would run
    named        rejected with fessim's own error (ScenarioError, or exit 2 with one line) naming the field
    unnamed      rejected with fessim's own error that does not name the mutated field
    crash        any other exception, a traceback, an "unexpected error" (exit 1) or a time-out

The mutations come from the documents themselves: a random field (leaf or table) gets a value of another type
(bool, string, TOML date, NaN, inf, huge number, list, table, deep nesting), or is deleted, or gets an unknown
sibling; some files get non-UTF-8 bytes or are cut short. Run it on an older checkout with PYTHONPATH=<that>/src
to get the "before" column; it uses only load_scenario, ScenarioError, study_runs and `python -m fessim`.
"""

from __future__ import annotations

import argparse
import collections
import copy
import datetime
import os
import random
import subprocess
import sys
import tempfile
import tomllib
from pathlib import Path

import tomli_w

from fessim.config.scenario import ScenarioError, build_scenario, load_scenario
from fessim.execution.study import study_runs

BASE_SCENARIOS = [
    {"exercise": "cycling", "duration_s": 0.1, "seed": 1,
     "reference": {"kind": "ramp", "initial_velocity_deg_s": 200.0, "final_velocity_deg_s": 300.0,
                   "change_time_s": 0.05, "ramp_end_time_s": 0.08},
     "controller": {"name": "qhg-pi@thesis", "parameters": {"kp": 2.0},
                    "opposing_gain": 0.5},
     "environment": {"noise": {"enabled": True, "velocity_amplitude_deg_s": 5.0},
                     "load": {"kind": "viscous", "damping_n_m_s_rad": 2.0},
                     "fatigue": {"enabled": True, "fatigue_time_constant_s": 30.0}},
     "subject": {"height_m": 1.8, "mass_kg": 75.0},
     "equipment": {"drivetrain_inertia_kg_m2": 2.0},
     "simulation": {"control_period_s": 0.02, "accuracy": 1e-4, "min_step_s": 1e-8, "max_step_s": 0.01,
                    "rigid_tendons": False, "energetics": True}},
    {"exercise": "cycling", "duration_s": 0.1,
     "controller": {"name": "qhg-pi@thesis"},
     "stimulation": {"model": "ding2007", "update_period_s": 0.004,
                     "channel": {"frequency_hz": 30.0, "current_range_ma": [10.0, 80.0]},
                     "channels": {"RQ": {"pulse_width_range_us": [50.0, 400.0], "saturation": 400.0}}},
     "tuning": {"optimizer": "cmaes", "population": 4, "generations": 2, "parameters": ["kp"],
                "bounds": {"kp": [0.0, 5.0]}, "fitness": "velocity-error"}},
    {"exercise": "rowing", "duration_s": 0.1, "controller": {"name": "constant-0.50"},
     "equipment": {"arm_pull_force_n": 100.0}, "simulation": {"accuracy": 1e-5}},
]
BASE_STUDY = {
    "name": "fuzz",
    "base": {"duration_s": 0.1},
    "grid": [{"controllers": ["qh-manual", {"name": "qhg-pi@thesis", "label": "pi"}], "seeds": [0, 1],
              "environments": {"none": {}, "noise": {"noise": {"enabled": True}}},
              "subjects": {"base": {}, "short": {"height_m": 1.7}}}],
}


NEWER_FIELDS = {"stimulation", "min_step_s", "max_step_s"}  # absent before issue 11: --portable drops them


def without_newer_fields(node: object) -> object:
    if isinstance(node, dict):
        return {k: without_newer_fields(v) for k, v in node.items() if k not in NEWER_FIELDS}
    return node


def check_bases() -> None:
    """The documents the fuzz breaks are valid as they stand."""
    for document in BASE_SCENARIOS:
        build_scenario(document)
    study_runs(BASE_STUDY)


def deep(levels: int) -> object:
    value: object = 1.0
    for _ in range(levels):
        value = [value]
    return value


ODD_VALUES = [True, False, "abc", "1.0", "", "x" * 5000, datetime.date(2026, 12, 15), datetime.time(10, 30),
              datetime.datetime(2026, 12, 15, 10, 30), float("nan"), float("inf"), float("-inf"), -1, 0, -1e308,
              1e308, 2 ** 63, [], [1.0, 2.0], ["a"], {}, {"x": 1.0}, deep(200)]


def paths(node: object, prefix: tuple = ()) -> list[tuple]:
    """Every key path in a document, tables and leaves."""
    found = []
    if isinstance(node, dict):
        for key, value in node.items():
            found.append(prefix + (key,))
            found.extend(paths(value, prefix + (key,)))
    elif isinstance(node, list):
        for index, value in enumerate(node):
            found.extend(paths(value, prefix + (index,)))
    return found


def mutate(document: dict, rng: random.Random) -> tuple[dict, tuple]:
    """A copy of the document with one random field broken; returns it and the broken path."""
    document = copy.deepcopy(document)
    path = rng.choice(paths(document))
    parent = document
    for key in path[:-1]:
        parent = parent[key]
    leaf = path[-1]
    action = rng.random()
    if action < 0.75:
        parent[leaf] = copy.deepcopy(rng.choice(ODD_VALUES))
    elif action < 0.85 and isinstance(parent, dict):
        del parent[leaf]
    elif isinstance(parent, dict):
        parent[f"{leaf}_typo"] = 1.0
        path = path[:-1] + (f"{leaf}_typo",)
    else:
        parent[leaf] = "abc"
    return document, path


def toml_bytes(document: dict, rng: random.Random) -> bytes:
    """The document as TOML, now and then with non-UTF-8 bytes or cut short."""
    try:
        text = tomli_w.dumps(document).encode()
    except (TypeError, ValueError, RecursionError):  # tomli_w cannot write it: a hand-written oddity instead
        text = b"duration_s = 1979-05-27T07:32:00Z\n"
    roll = rng.random()
    if roll < 0.05:
        at = rng.randrange(len(text))
        return text[:at] + b"\xff\xfe" + text[at:]
    if roll < 0.10:
        return text[: rng.randrange(1, len(text))]
    return text


def names_field(message: str, path: tuple) -> bool:
    words = [str(part) for part in path if not isinstance(part, int)]
    return any(word in message for word in words[-2:]) if words else True


def classify(call, path: tuple | None) -> str:
    try:
        call()
    except ScenarioError as error:
        message = str(error)
        if "\n" in message:
            return "unnamed"
        return "named" if path is None or names_field(message, path) else "unnamed"
    except BaseException as error:  # noqa: BLE001 - what the fuzz counts
        return f"crash:{type(error).__name__}"
    return "accepted"


def fuzz_documents(count: int, rng: random.Random, folder: Path) -> tuple[collections.Counter, list[Path]]:
    outcomes: collections.Counter = collections.Counter()
    files = []
    for index in range(count):
        document, path = mutate(rng.choice(BASE_SCENARIOS), rng)
        raw = toml_bytes(document, rng)
        file = folder / f"scenario_{index:03d}.toml"
        file.write_bytes(raw)
        files.append(file)
        try:
            tomllib.loads(raw.decode())
            broken_path = path
        except (UnicodeDecodeError, tomllib.TOMLDecodeError, RecursionError):
            broken_path = None  # the file itself is broken: any one-line own error names it
        outcomes[classify(lambda: load_scenario(file), broken_path)] += 1
    return outcomes, files


def fuzz_studies(count: int, rng: random.Random) -> collections.Counter:
    outcomes: collections.Counter = collections.Counter()
    for _ in range(count):
        document, path = mutate(BASE_STUDY, rng)
        outcomes[classify(lambda: study_runs(document), path)] += 1
    return outcomes


def run_cli(arguments: list[str], cwd: Path, timeout_s: float = 120.0) -> str:
    """How one `python -m fessim ...` ended: accepted (ran), named (exit 2, one line), unnamed or crash."""
    try:
        done = subprocess.run([sys.executable, "-m", "fessim", *arguments], cwd=cwd, capture_output=True,
                              text=True, timeout=timeout_s, env={**os.environ, "COLUMNS": "200"})
    except subprocess.TimeoutExpired:
        return "crash:timeout"
    output = done.stdout + done.stderr
    if "Traceback" in output:
        return "crash:traceback"
    if done.returncode == 2:
        lines = [line for line in done.stderr.splitlines() if line.strip()]
        return "named" if len(lines) == 1 else "unnamed"
    if done.returncode == 0 or (done.returncode == 1 and "unexpected" not in output.lower()
                                and "results in" in output):
        return "accepted"
    return f"crash:exit{done.returncode}"


def bad_flags(folder: Path) -> list[list[str]]:
    existing_file = folder / "a_file.txt"
    existing_file.write_text("not a folder\n")
    binary = folder / "binary.toml"
    binary.write_bytes(b"\x00\xff\xfe duration_s = 1\n")
    short = ["--duration", "0.1", "--no-progress"]
    flags = [["--duration", value] for value in ("inf", "nan", "-1", "0", "abc", "1e9")]
    flags += [["--noise", "--noise-velocity", value] for value in ("inf", "nan", "-5")]
    flags += [["--accuracy", value] for value in ("0", "2", "nan", "1e-300")]
    flags += [["--noise", "--seed", "-1"], ["--seed", "1.5"], ["--seed", str(2 ** 70)]]
    flags += [["--height", value] for value in ("0.1", "inf", "nan", "9")]
    flags += [["--mass", value] for value in ("-3", "inf")]
    flags += [["--load", "bogus"], ["--load", "constant", "--load-torque", "inf"], ["--load-damping", "-2"]]
    flags += [["--fatigue", "--fatigue-tf", value] for value in ("0", "-1", "nan")]
    flags += [["--stimulation", "bogus"], ["--fidelity", "bogus"], ["--reference", "bogus"]]
    flags += [["--controller", value] for value in ("bogus", "nowhere.py:X", "os:path", "fessim.cli.main:app",
                                                    "constant-0.50", "")]
    flags += [["--out", str(existing_file)], ["--out", "/proc/fessim-not-writable"]]
    runs = [["run", "cycling", *flag, *(short[2:] if "--duration" in flag else short)] for flag in flags]
    runs += [["run", str(folder / "missing.toml"), *short], ["run", str(folder), *short],
             ["run", str(binary), *short], ["study", str(folder / "missing.toml")], ["study", str(binary)],
             ["report", str(existing_file)], ["compare", str(existing_file)]]
    return runs


def table(title: str, outcomes: collections.Counter) -> None:
    total = sum(outcomes.values())
    print(f"\n{title}: {total}")
    for outcome, count in sorted(outcomes.items()):
        print(f"  {outcome:28s} {count:5d}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--documents", type=int, default=500)
    parser.add_argument("--studies", type=int, default=200)
    parser.add_argument("--cli", type=int, default=30, help="mutated scenario files run through `fessim run`")
    parser.add_argument("--flags", type=int, default=1, help="0 skips the bad flag values")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--portable", action="store_true",
                        help="leave out the fields older checkouts lack, to compare before and after on the same documents")
    arguments = parser.parse_args()
    if arguments.portable:
        BASE_SCENARIOS[:] = [without_newer_fields(document) for document in BASE_SCENARIOS]
    check_bases()
    rng = random.Random(arguments.seed)
    with tempfile.TemporaryDirectory() as temporary:
        folder = Path(temporary)
        scenario_outcomes, files = fuzz_documents(arguments.documents, rng, folder)
        table("mutated scenario files (load_scenario)", scenario_outcomes)
        table("mutated study documents (study_runs)", fuzz_studies(arguments.studies, rng))
        if arguments.cli:
            outcomes = collections.Counter(
                run_cli(["run", str(file), "--out", str(folder / f"out_{index}"), "--no-progress"], folder)
                for index, file in enumerate(rng.sample(files, min(arguments.cli, len(files)))))
            table("mutated scenario files through `fessim run`", outcomes)
        if arguments.flags:
            outcomes = collections.Counter()
            for flags in bad_flags(folder):
                outcome = run_cli(flags, folder)
                outcomes[outcome] += 1
                if outcome not in ("named", "accepted"):
                    print(f"  {outcome}: fessim {' '.join(flags)}")
            table("bad flag values and paths", outcomes)


if __name__ == "__main__":
    main()
