"""The trace of one run, recorded column by column in chunks so memory stays flat however long the run.

Each control step appends one row (a mapping of column name to a number or a string), kept as a
list of its numbers (one C-level pass over the columns) until a chunk is full; a full chunk becomes
one Parquet row group, appended to the trace file when there is one, or kept as an Arrow table in
memory otherwise. `close()` returns the trace:
all of it in memory, or from a file its measures' columns only (`summary_columns`): an hour's
per-muscle columns would more than double the memory a run needs at its end.
"""

from __future__ import annotations

import json
import os
import re
from pathlib import Path
from typing import Mapping

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from fessim.core.stopping import stop_signals_deferred

# Where pandas keeps a DataFrame's attrs in a Parquet file, so pd.read_parquet restores them.
PANDAS_ATTRS_KEY = "PANDAS_ATTRS"
# 1000 control steps (20 s at 50 Hz) per chunk: about 0.7 MB of buffers for a cycling trace.
CHUNK_ROWS = 1000


# Per-muscle signals: in the file, left out of the summary that metrics and figures read.
PER_MUSCLE = re.compile(r"^(activation_.+|(metabolic|heat_am|heat_sl|work_rate)_(?!total_).+_w_kg)$")


def summary_columns(columns) -> list[str]:
    """The trace columns that metrics and figures read: all but the per-muscle ones."""
    return [name for name in columns if not PER_MUSCLE.match(name)]


def read_trace(path: Path, summary: bool = False) -> pd.DataFrame:
    """A trace file as a DataFrame with its attrs; summary: its summary columns only."""
    columns = summary_columns(pq.read_schema(path).names) if summary else None
    table = pq.read_table(path, columns=columns)
    attrs = json.loads((table.schema.metadata or {}).get(PANDAS_ATTRS_KEY.encode(), b"{}"))
    trace = table.to_pandas(split_blocks=True, self_destruct=True)
    del table
    pa.default_memory_pool().release_unused()
    trace.attrs = attrs
    return trace


class TraceRecorder:
    """Collects a run's trace rows; with `path`, streams them to that Parquet file.

    The first row fixes the columns and their kinds (text or float64). A later row may leave a
    column out (it is recorded as NaN or empty text) but may not bring a new one.
    The file is written beside `path` and moved onto it by close(), so a half-written chunk is
    never taken for a trace.
    """

    def __init__(self, path: Path | None = None, chunk_rows: int = CHUNK_ROWS):
        self.path = Path(path) if path is not None else None
        self.chunk_rows = chunk_rows
        self.rows = 0
        self._columns: list[str] | None = None
        self._known: frozenset[str] = frozenset()
        self._text_columns: set[str] = set()
        self._number_columns: list[str] = []
        self._numbers: list[list] = []  # per row, its numbers in _number_columns order (None: missing)
        self._texts: dict[str, list[str]] = {}
        self._filled = 0
        self._tables: list[pa.Table] = []
        self._writer: pq.ParquetWriter | None = None
        self._partial = self.path.with_name(f".{self.path.name}.partial") if self.path else None

    def append(self, row: Mapping[str, float | str]) -> None:
        """Record one control step's signals."""
        if self._columns is None:
            self._start(row)
        elif not self._known.issuperset(row):
            unknown = sorted(set(row) - self._known)
            raise ValueError(f"trace column(s) {', '.join(unknown)} appeared after the first step")
        self._numbers.append(list(map(row.get, self._number_columns)))
        for name, texts in self._texts.items():
            texts.append(str(row.get(name, "")))
        self._filled += 1
        self.rows += 1
        if self._filled == self.chunk_rows:
            self._flush()

    def close(self, attrs: Mapping[str, str] | None = None) -> pd.DataFrame:
        """Write what is left, close the file and return the trace (empty with no rows): in
        memory all of it, from a file its summary columns.

        attrs: stored with the file and returned as the DataFrame's attrs (e.g. the run's status).
        """
        attrs = dict(attrs or {})
        if self._columns is None:
            trace = pd.DataFrame()
            trace.attrs = attrs
            if self.path is not None:
                trace.to_parquet(self.path)
            return trace
        self._flush()
        if self._writer is None:
            trace = pa.concat_tables(self._tables).to_pandas()
        else:
            self._writer.add_key_value_metadata({PANDAS_ATTRS_KEY: json.dumps(attrs)})
            self._writer.close()
            os.replace(self._partial, self.path)
            return read_trace(self.path, summary=True)
        trace.attrs = attrs
        return trace

    def _start(self, row: Mapping[str, float | str]) -> None:
        self._columns = list(row)
        self._known = frozenset(self._columns)
        self._text_columns = {name for name, value in row.items() if isinstance(value, str)}
        self._number_columns = [name for name in self._columns if name not in self._text_columns]
        self._texts = {name: [] for name in self._columns if name in self._text_columns}

    def _flush(self) -> None:
        if self._filled == 0:
            return
        numbers = np.array(self._numbers, dtype=float).reshape(self._filled, -1)  # None becomes NaN
        number_column = {name: j for j, name in enumerate(self._number_columns)}
        table = pa.table({name: (pa.array(self._texts[name], pa.string()) if name in self._text_columns
                                 else pa.array(numbers[:, number_column[name]].copy(), pa.float64()))
                          for name in self._columns})
        with stop_signals_deferred():  # a Ctrl-C between writing the chunk and emptying it wrote it twice
            if self.path is None:
                self._tables.append(table)
            else:
                if self._writer is None:
                    self.path.parent.mkdir(parents=True, exist_ok=True)
                    # No stored Arrow schema: readers then take the file's key-value metadata, where
                    # close() puts the attrs, as the schema's (float64 and text need nothing more).
                    self._writer = pq.ParquetWriter(self._partial, table.schema, store_schema=False)
                self._writer.write_table(table)
            for texts in self._texts.values():
                texts.clear()
            self._numbers.clear()
            self._filled = 0
