"""The study's table, written row by row as runs finish, and read back to resume.

The journal is a CSV file (``runs.csv`` in the study's directory), one row per run, keyed
by the run's index in the design. Rows are appended and flushed as each batch of runs comes
back, so a study that is interrupted (Ctrl-C, ``kill -9``, a machine that goes down) keeps
every run that finished; numbers are written with ``repr`` and so read back bit for bit.
A process killed in the middle of a write leaves at most one partial last line: reading
cuts it off (and truncates the file there, so that the next row starts on a line of its
own). A resumed study skips every run the journal holds, and a run is never written twice.

``study.json`` beside it records the study's fingerprint: a directory holding another
study (another design, other outputs, another netlist) is refused, not mixed.

The waveforms a study keeps (``run_study(keep=...)``) go to ``traces/run_<index>.parquet``,
one file per run (columns ``t``, from the beat's start, then ``P[node]``, ``Q[element]``,
``V[element]`` as kept), written (atomically) before the run's row: a run in the journal
has its file, and a resumed study reads the files of the runs it does not compute again.
"""
from __future__ import annotations

import csv
import io
import json
import math
import os
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow
import pyarrow.parquet as parquet

from ..errors import Issue, NetlistError
from ..runs import Trace
from .spec import STATUS_COLUMNS, Study

JOURNAL = "runs.csv"
META = "study.json"
TABLE = "table.parquet"
TRACES = "traces"  # the directory of the kept waveforms, one Parquet file per run
KINDS = ("P", "Q", "V")


def columns(study: Study) -> list[str]:
    return ["run", *study.parameters, *study.outputs, *STATUS_COLUMNS]


def _cell(value) -> str:
    if isinstance(value, float):
        return repr(value)
    return "" if value is None else str(value)


class Journal:
    """The rows of one study: in ``directory`` (resumable), or in memory when it is None."""

    def __init__(self, study: Study, directory: str | os.PathLike | None):
        self.study = study
        self.columns = columns(study)
        self.floats = set(study.parameters) | set(study.outputs) | {"seconds"}
        self.rows: dict[int, dict] = {}
        self.directory = Path(directory) if directory is not None else None
        self._fh = None
        if self.directory is not None:
            self._open()

    @property
    def path(self) -> Path | None:
        return self.directory / JOURNAL if self.directory is not None else None

    def _open(self):
        self.directory.mkdir(parents=True, exist_ok=True)
        meta = self.directory / META
        fingerprint = self.study.fingerprint()
        if meta.exists():
            try:
                recorded = json.loads(meta.read_text(encoding="utf-8")).get("fingerprint")
            except (OSError, ValueError):
                recorded = None
            if recorded != fingerprint:
                raise NetlistError(Issue(
                    f"{self.directory} holds the results of another study (or of this one "
                    "before its file, design or netlist changed): give another -o DIR, or "
                    "delete that directory to start again", self.study.file,
                    code="study-other-directory"))
        else:
            meta.write_text(json.dumps(self.study.summary(), indent=2, default=str) + "\n",
                            encoding="utf-8")
        path = self.path
        if path.exists():
            self._read(path)
        else:
            with open(path, "w", newline="", encoding="utf-8") as fh:
                csv.writer(fh).writerow(self.columns)
        self._fh = open(path, "a", newline="", encoding="utf-8")

    def _read(self, path: Path):
        data = path.read_bytes()
        end = data.rfind(b"\n") + 1
        if end < len(data):  # a partial last line: a write that was killed half-way
            with open(path, "r+b") as fh:
                fh.truncate(end)
            data = data[:end]
        reader = csv.reader(io.StringIO(data.decode("utf-8")))
        header = next(reader, None)
        if header != self.columns:
            raise NetlistError(Issue(f"{path} does not have this study's columns "
                                     f"({', '.join(self.columns)})", self.study.file,
                                     code="study-other-directory"))
        for cells in reader:
            if len(cells) != len(self.columns):
                continue
            row = self._parse(cells)
            if row is not None:
                self.rows.setdefault(row["run"], row)

    def _parse(self, cells) -> dict | None:
        row = {}
        try:
            for name, cell in zip(self.columns, cells):
                if name in ("run", "beats"):
                    row[name] = int(cell)
                elif name in self.floats:
                    row[name] = float(cell) if cell != "" else math.nan
                else:
                    row[name] = cell
        except ValueError:
            return None
        return row

    @property
    def done(self) -> set[int]:
        return set(self.rows)

    def append(self, rows: list[dict]) -> None:
        """Record finished runs (a run already recorded is not written again)."""
        new = [r for r in rows if r["run"] not in self.rows]
        for r in new:
            self.rows[r["run"]] = r
        if self._fh is not None and new:
            buffer = io.StringIO()
            writer = csv.writer(buffer)
            for r in new:
                writer.writerow([_cell(r.get(c)) for c in self.columns])
            self._fh.write(buffer.getvalue())  # one write: at most one partial line
            self._fh.flush()

    def trace_path(self, run: int) -> Path:
        return self.directory / TRACES / f"run_{run:06d}.parquet"

    def write_trace(self, run: int, trace: Trace) -> None:
        """A run's kept waveforms, as a file of their own (nothing without a directory)."""
        if self.directory is None:
            return
        columns = {"t": np.asarray(trace.t, dtype=float)}
        for kind in KINDS:
            for name, values in getattr(trace, kind).items():
                columns[f"{kind}[{name}]"] = np.asarray(values, dtype=float)
        path = self.trace_path(run)
        path.parent.mkdir(exist_ok=True)
        tmp = path.with_name(path.name + ".tmp")
        parquet.write_table(pyarrow.table(columns), tmp)
        os.replace(tmp, path)  # whole or not at all, as the journal's rows

    def check_traces(self, runs, keep: dict[str, tuple[str, ...]]) -> None:
        """Refuse to resume with other waveforms than the files of ``runs`` (the runs an
        earlier call computed) hold: their traces would come back without what ``keep``
        asks for. Raises :class:`NetlistError` (``study-other-traces``)."""
        if self.directory is None:
            return
        wanted = sorted(f"{kind}[{name}]" for kind, names in keep.items() for name in names)
        for run in runs:
            path = self.trace_path(run)
            if not path.exists():
                continue
            held = sorted(c for c in parquet.read_schema(path).names if c != "t")
            if held != wanted:
                raise NetlistError(Issue(
                    f"{self.directory / TRACES} holds the waveforms {', '.join(held)} of the "
                    f"runs computed before; this call keeps {', '.join(wanted)}: keep the "
                    "same waveforms, or give another -o DIR", self.study.file,
                    code="study-other-traces"))

    def read_traces(self, runs) -> dict[int, Trace]:
        """The kept waveforms of those of ``runs`` that have a file (a run computed by a
        call without ``keep=`` has none)."""
        out: dict[int, Trace] = {}
        if self.directory is None:
            return out
        for run in runs:
            path = self.trace_path(run)
            if not path.exists():
                continue
            table = parquet.read_table(path)
            t = table.column("t").to_numpy()
            tables: dict[str, dict[str, np.ndarray]] = {kind: {} for kind in KINDS}
            for column in table.column_names:
                if column != "t" and column[:2] in ("P[", "Q[", "V[") and column.endswith("]"):
                    tables[column[0]][column[2:-1]] = table.column(column).to_numpy()
            out[run] = Trace(t, tables["P"], tables["Q"], tables["V"],
                             float(t[-1] - t[0]) if len(t) else 0.0)
        return out

    def close(self) -> None:
        if self._fh is not None:
            self._fh.close()
            self._fh = None

    def frame(self) -> pd.DataFrame:
        """The table: one row per recorded run, in the design's order."""
        rows = [self.rows[k] for k in sorted(self.rows)]
        df = pd.DataFrame(rows, columns=self.columns)
        df["run"] = df["run"].astype("int64")
        df["beats"] = df["beats"].astype("int64")
        for c in self.floats:
            df[c] = df[c].astype("float64")
        df["status"] = df["status"].astype(str)
        df["reason"] = df["reason"].fillna("").astype(str)
        return df

    def write_table(self) -> Path | None:
        """The table as Parquet beside the journal (rewritten whole, atomically)."""
        if self.directory is None:
            return None
        path = self.directory / TABLE
        tmp = path.with_suffix(".parquet.tmp")
        self.frame().to_parquet(tmp, index=False)
        os.replace(tmp, path)
        return path
