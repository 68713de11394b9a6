"""The OpenSim states of a run, streamed to a .sto file that the OpenSim GUI opens to replay it.

The Manager's own recording (its Storage and StatesTrajectory) keeps every integrator step in
memory and slows each step as it grows, so the plant switches it off and the loop hands each
control instant's state here instead. Rows go to a body file as they come, in chunks; close()
writes the header (which holds the row count) and the body into the .sto file. read_states reads
one back (`fessim animate`), checking it holds the rows its header counts.
"""

from __future__ import annotations

import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np
import opensim as osim
import pandas as pd

from fessim.core.atomic import atomic_path

CHUNK_ROWS = 1000


class StatesFile:
    """States at chosen instants, in the layout of OpenSim's STOFileAdapter (version 3).

    model_name: the first header line; labels: the state variables' paths, in the order of the
    values appended (Model.getStateVariableNames()).
    """

    def __init__(self, path: Path, model_name: str, labels: Sequence[str], chunk_rows: int = CHUNK_ROWS):
        self.path = Path(path)
        self.model_name = model_name
        self.labels = list(labels)
        self.rows = 0
        self._chunk = np.empty((chunk_rows, len(self.labels) + 1))
        self._filled = 0
        self._body_path = self.path.with_name(f".{self.path.name}.body")
        self._body = open(self._body_path, "w")

    def append(self, time_s: float, values: np.ndarray) -> None:
        """Record the state variables' values (SI units, radians) at time_s."""
        self._chunk[self._filled, 0] = time_s
        self._chunk[self._filled, 1:] = values
        self._filled += 1
        self.rows += 1
        if self._filled == len(self._chunk):
            self._flush()

    def close(self) -> None:
        """Write the .sto file (nothing when no state was recorded) and remove the body file."""
        self._flush()
        self._body.close()
        if self.rows:
            with atomic_path(self.path) as partial, open(partial, "w") as out, open(self._body_path) as body:
                out.write(f"{self.model_name}\ninDegrees=no\nnColumns={len(self.labels) + 1}\n"
                          f"nRows={self.rows}\nDataType=double\nversion=3\n"
                          f"OpenSimVersion={osim.GetVersionAndDate()}\nendheader\n")
                out.write("\t".join(["time", *self.labels]) + "\n")
                shutil.copyfileobj(body, out)
        self._body_path.unlink()

    def _flush(self) -> None:
        if self._filled:
            # np.savetxt's text (%.17g, tab-separated), formatted from Python floats: half its time
            line = "\t".join(["%.17g"] * self._chunk.shape[1]) + "\n"
            self._body.write("".join(line % tuple(row) for row in self._chunk[:self._filled].tolist()))
            self._filled = 0


class StatesFileError(ValueError):
    """A states file that cannot be read whole; the message is one line."""


@dataclass(frozen=True)
class RecordedStates:
    """A states file's content: the state variables' paths, the times (s) and one row of values
    (SI units, radians) per time."""

    labels: tuple[str, ...]
    time_s: np.ndarray
    values: np.ndarray


def read_states(path: Path) -> RecordedStates:
    """The states of a .sto file as StatesFile writes it; StatesFileError when it is missing, has no
    header, or holds fewer rows or columns than its header says (a truncated file)."""
    path = Path(path)
    header = {}
    try:
        with open(path) as stream:
            for line in stream:
                if line.strip() == "endheader":
                    break
                key, _, value = line.strip().partition("=")
                header[key] = value
            else:
                raise StatesFileError(f"{path.name} has no 'endheader' line: not a states file, or truncated")
            labels = stream.readline().rstrip("\n").split("\t")
            columns = int(header.get("nColumns", len(labels)))
            if labels[:1] != ["time"] or len(labels) != columns:
                raise StatesFileError(f"{path.name}: its column labels are not the {columns} its header counts")
            try:
                values = pd.read_csv(stream, sep="\t", header=None, names=range(columns), dtype=float,
                                     engine="c").to_numpy()
            except (ValueError, pd.errors.ParserError):
                raise StatesFileError(f"{path.name} is truncated or damaged: a row is not {columns} numbers") from None
    except FileNotFoundError:
        raise StatesFileError(f"no {path.name} in {path.parent}") from None
    expected_rows = int(header.get("nRows", -1))
    whole = len(values) - int(bool(len(values)) and np.isnan(values[-1]).any())
    if whole != expected_rows or len(values) != expected_rows:
        raise StatesFileError(f"{path.name} is truncated: {whole} whole rows of the {expected_rows} its header counts")
    if not len(values):
        raise StatesFileError(f"{path.name} holds no states")
    return RecordedStates(tuple(labels[1:]), values[:, 0], values[:, 1:])
