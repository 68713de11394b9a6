"""The shape of a study document, checked before any run is expanded from it.

Each grid cell's scenario is validated by fessim.config.scenario; this checks what holds the cells: the
tables and arrays of `[base]` and `[[grid]]`, so a list where a table belongs (or a date where a
seed belongs) is one error naming the field, never a crash.
"""

from __future__ import annotations

import json
from typing import Annotated, Any

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator

from fessim.core.documents import ScenarioError, arrays_as_tuples, one_line, plain_json

STUDY = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False, strict=True)


class GridController(BaseModel):
    """A grid's controller given as a table: a name, an optional label, and the scenario's
    controller fields (parameters, windows_deg, ...), which the scenario validates."""

    model_config = ConfigDict(extra="allow", frozen=True, strict=True)
    name: str
    label: str | None = None


class StudyGrid(BaseModel):
    """One `[[grid]]` table: its runs are every combination of these."""

    model_config = STUDY
    controllers: tuple[GridController, ...] = ()
    environments: dict[str, dict[str, Any]] = Field(default_factory=dict)
    subjects: dict[str, dict[str, Any]] = Field(default_factory=dict)
    seeds: tuple[Annotated[int, Field(ge=0)], ...] = ()

    @field_validator("controllers", mode="before")
    @classmethod
    def _names_as_tables(cls, controllers: Any) -> Any:
        """A controller given by its name alone is the table {name = ...}."""
        if isinstance(controllers, tuple):
            return tuple({"name": c} if isinstance(c, str) else c for c in controllers)
        return controllers


class StudyFile(BaseModel):
    """A study document: a name, the base scenario every run starts from, its grids, and the cluster."""

    model_config = STUDY
    name: str | None = None
    base: dict[str, Any] = Field(default_factory=dict)
    grid: tuple[StudyGrid, ...] = ()
    cluster: dict[str, Any] | None = None  # where the runs go: checked by fessim.execution.cluster

    @field_validator("grid", mode="before")
    @classmethod
    def _one_table_is_one_grid(cls, grid: Any) -> Any:
        return (grid,) if isinstance(grid, dict) else grid

    @property
    def grids(self) -> tuple[StudyGrid, ...]:
        """The grid tables; none means one grid of the base scenario alone."""
        return self.grid or (StudyGrid(),)


def parse_study(data: Any) -> StudyFile:
    """The study document checked; ScenarioError with one line naming the bad field."""
    if not isinstance(data, dict):
        raise ScenarioError(f"study: must be a table with base and grid, got {type(data).__name__}")
    try:
        return StudyFile.model_validate(arrays_as_tuples(json.loads(plain_json(data, "study"))), strict=True)
    except ValidationError as error:
        raise ScenarioError(one_line(error, "study", StudyFile)) from None
