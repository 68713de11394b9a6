"""A study's (or a tuning's) folder: one results folder per scenario under runs/, named by its hash,
beside the study's summary. The only place that spells this layout."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from fessim.store.results_folder import ResultsFolder

RUN_KEY_LENGTH = 16  # hex digits of the scenario hash that name a run's folder


def run_key(scenario) -> str:
    """The name of a scenario's run folder in a study: the first RUN_KEY_LENGTH digits of its hash."""
    return scenario.digest()[:RUN_KEY_LENGTH]


@dataclass(frozen=True)
class StudyFolder:
    """path/runs/<key>/ (each a ResultsFolder) and path/summary.parquet, summary.csv."""

    path: Path

    def __post_init__(self):
        object.__setattr__(self, "path", Path(self.path))

    @property
    def runs_path(self) -> Path:
        return self.path / "runs"

    def run_path(self, key: str) -> Path:
        """The folder of the run named `key` (a run_key, or the summary's `run` column)."""
        return self.runs_path / str(key)

    def run(self, key: str) -> ResultsFolder:
        return ResultsFolder(self.run_path(key))

    def run_of(self, scenario) -> ResultsFolder:
        return self.run(run_key(scenario))

    def summary_path(self, suffix: str = "parquet") -> Path:
        return self.path / f"summary.{suffix}"

    def create(self) -> None:
        """Make the folder and its runs/ directory."""
        self.runs_path.mkdir(parents=True, exist_ok=True)

    @property
    def source_path(self) -> Path:
        return self.path / "study_source.txt"

    def source_problem(self, source: Path) -> str | None:
        """Why this folder should not take the study of `source` (a study file), or None: it holds the
        runs of another study file. Call claim(source) once the study may go on."""
        if not self.source_path.is_file():
            return None
        recorded = self.source_path.read_text().strip()
        if recorded == str(Path(source).resolve()):
            return None
        return f"{self.path} holds the study of {recorded}; give another --out, or --force to mix them"

    def claim(self, source: Path) -> None:
        """Record `source` as the study file whose runs this folder holds."""
        self.path.mkdir(parents=True, exist_ok=True)
        self.source_path.write_text(f"{Path(source).resolve()}\n")


def default_study_folder(study_file: Path, name: str | None = None) -> Path:
    """studies/<the study's name>, or studies/<its path, folders joined by '-'> (relative to the working
    directory when inside it): two study files never share a default folder."""
    if name:
        return Path("studies") / name
    path = Path(study_file).resolve().with_suffix("")
    try:
        parts = path.relative_to(Path.cwd().resolve()).parts
    except ValueError:
        parts = path.parts[-2:]
    return Path("studies") / "-".join(parts)
