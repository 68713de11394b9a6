"""The OpenSim states of a run, streamed to a .sto file that the OpenSim GUI opens to replay it.

The Manager's own recording (its Storage and StatesTrajectory) keeps every integrator step in
memory and slows each step as it grows, so the plant switches it off and the loop hands each
control instant's state here instead. Rows go to a body file as they come, in chunks; close()
writes the header (which holds the row count) and the body into the .sto file.
"""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import Sequence

import numpy as np
import opensim as osim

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
            np.savetxt(self._body, self._chunk[:self._filled], fmt="%.17g", delimiter="\t")
            self._filled = 0
