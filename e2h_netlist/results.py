"""What a run returns, and the constants every integrator shares.

The model (``solve.py``), the periodic-steady-state search (``steady.py``) and the compiled
integrators (``integrators/``) all return a :class:`Result`; this module imports none of them,
only :mod:`e2h_netlist.metrics` for the summaries, so that they can all use it without
importing one another in a circle.

A result is by name: ``res.P[node]``, ``res.Q[element]``, ``res.V[element]``, in the
netlist's unit system (``docs/netlist-format.md``, "Units"; by convention mmHg, ml, s, flows
in ml/s): ``res.units`` says which. For a reader it
offers a short ``repr``, :meth:`Result.to_dataframe` (pandas, the units in ``df.attrs``),
:meth:`Result.summary` (mean, max and min of everything, and every chamber's metrics) and
:meth:`Result.to_csv` / :meth:`Result.from_csv`.

CSV files keep the column names of ``docs/netlist-format.md`` exactly (``t``, ``P[node]``,
``Q[element]``, ``V[element]``), so that any CSV reader finds them; the units and the absolute
start time go into a sidecar ``<file>.meta.json`` (:func:`meta_path`) rather than into the
header, where they would change the names.
"""
from __future__ import annotations

import csv
import json
import logging
import os
import re
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, TextIO

import numpy as np

from . import metrics
from .errors import NetlistError

if TYPE_CHECKING:  # annotations only
    import pandas as pd

METHODS = ("BDF", "LSODA", "Radau", "CVODE")  # CVODE: integrators/cvode.py, backend "c"
AUTO = "auto"  # the fastest accurate path available: C + CVODE, else numpy + scipy's BDF
LOG = logging.getLogger("e2h_netlist")
_told: set[str] = set()


def notice(message: str) -> None:
    """Say once per process, as one line on stderr, which path a run takes instead of the
    fastest one and why (through :mod:`logging`: no source line, and a program that
    configures logging decides where it goes)."""
    if message not in _told:
        _told.add(message)
        LOG.warning("e2h-netlist: %s", message)
SPARSE_FROM = 60  # states; from here on the Jacobian is handed over as a sparse matrix
UNITS = metrics.UNITS  # t: s, P: mmHg, Q: ml/s, V: ml
# a result column that names a quantity: its letter and the node or element
COLUMN = re.compile(r"([PQV])\[([^\[\]]+)\]\Z")


def unit_of(column: str, units: dict[str, str] | None = None) -> str:
    """The unit of a result column: ``"t"``, ``"P[node]"``, ``"Q[element]"``, ``"V[element]"``,
    ``units`` by letter (:func:`~e2h_netlist.metrics.quantity_units`; default the convention)."""
    units = units or UNITS
    if column == "t":
        return units["t"]
    match = COLUMN.match(column)
    if match is None:
        raise NetlistError(f"{column!r} names no quantity: expected t, P[node], Q[element] or "
                           "V[element]")
    return units[match.group(1)]


def meta_path(csv_path: str | os.PathLike) -> Path:
    """The sidecar of a CSV file: ``run.csv`` -> ``run.meta.json`` (units, absolute start)."""
    path = Path(csv_path)
    return path.with_name(path.stem + ".meta.json")


@dataclass
class Summary:
    """What :meth:`Result.summary` returns: ``quantities`` (one row per ``P[node]``,
    ``Q[element]`` and ``V[element]``: unit, mean, max, min) and ``chambers`` (one row per
    chamber: its valves and metrics), both pandas DataFrames; ``str()`` prints both."""

    name: str
    span: tuple[float, float]
    quantities: pd.DataFrame
    chambers: pd.DataFrame
    periodic: bool
    chamber_units: dict[str, str] = field(default_factory=lambda: dict(metrics.CHAMBER_UNITS))

    def flat(self, means_only: bool = False) -> dict[str, float]:
        """One dict: ``"mean P[aorta]"``, ``"max P[aorta]"``, ... and ``"<chamber> EDV"``, ...
        (with ``means_only``, the means and the chamber metrics)."""
        out: dict[str, float] = {}
        stats = ("mean",) if means_only else ("mean", "max", "min")
        for name, row in self.quantities.iterrows():
            for stat in stats:
                out[f"{stat} {name}"] = float(row[stat])
        for chamber, row in self.chambers.iterrows():
            for key, value in row.items():
                if key not in ("inflow_valve", "outflow_valve") and value == value:  # not NaN
                    out[f"{chamber} {key}"] = float(value)
        return out

    def __str__(self) -> str:
        import pandas as pd  # pandas is imported when a table is asked for, not with the package

        kind = "one periodic beat" if self.periodic else "a run that is not a periodic beat"
        lines = [f"{self.name}: t = {self.span[0]:.6g} to {self.span[1]:.6g} s ({kind})", ""]
        with pd.option_context("display.float_format", "{:.6g}".format,
                               "display.width", 120, "display.max_rows", 10000):
            lines.append(self.quantities.to_string())
            if len(self.chambers):
                units = self.chamber_units
                shown = self.chambers.rename(columns=lambda c: f"{c} ({units[c]})"
                                             if c in units else c)
                lines += ["", "chambers (valves found from the circuit):",
                          shown.T.to_string()]
        return "\n".join(lines)

    __repr__ = __str__


@dataclass(repr=False)
class Result:
    """A simulated trajectory: every node pressure, element flow and volume by name.

    ``model`` is the compiled model that ran it (set by the model; None for a result read
    back from CSV): the summaries find the circuit's chambers and valves through it.
    """

    t: np.ndarray
    y: np.ndarray  # states x times
    states: list[str]
    P: dict[str, np.ndarray]
    Q: dict[str, np.ndarray]
    V: dict[str, np.ndarray]
    params: dict[str, float]
    stats: dict = field(default_factory=dict)
    model: Any = field(default=None, compare=False)

    def __repr__(self) -> str:
        name = self.model.name if self.model is not None else "result"
        kind = type(self).__name__
        if len(self.t):
            span = f"t = {float(self.t[0]):.6g} to {float(self.t[-1]):.6g} s"
        else:
            span = "no times"
        states = ", ".join(self.states[:6]) + (", ..." if len(self.states) > 6 else "")
        n = len(self.states)
        return (f"<{kind} {name}: {span}, {len(self.t)} points, {n} state{'s' * (n != 1)}"
                f"{' (' + states + ')' if states else ''}; {len(self.P)} pressures, "
                f"{len(self.Q)} flows, {len(self.V)} volumes>")

    def __getstate__(self) -> dict:  # the compiled model stays behind (ctypes, caches)
        state = dict(self.__dict__)
        state["model"] = None
        return state

    @property
    def final_state(self) -> dict[str, float]:
        """The state at the last time, ready to pass as ``y0`` to restart."""
        return {name: float(v) for name, v in zip(self.states, self.y[:, -1])}

    def state_at(self, index: int) -> dict[str, float]:
        """The state at sample ``index``, by state name."""
        return {name: float(v) for name, v in zip(self.states, self.y[:, index])}

    # --- another tool's names -----------------------------------------------------------
    def foreign(self, tool: str, name: str) -> np.ndarray:
        """The result another tool names ``name``, in that tool's units, for a model
        imported from it: the importer records the tool's names on the netlist
        (``Netlist.result_names``), each the signed sum of our quantities equal to it."""
        net = self.model.netlist if self.model is not None else None
        names = net.result_names.get(tool) if net is not None else None
        if names is None:
            raise NetlistError(f"{tool}: this result's netlist was not imported from {tool} "
                               "(only a model compiled from the import's netlist knows "
                               "its names)")
        try:
            return names.values(self, name)
        except KeyError as exc:
            raise NetlistError(f"{tool}: {exc.args[0]}") from None

    def svzerod(self, name: str) -> np.ndarray:
        """svZeroDSolver's result ``name`` (``flow:INFLOW:branch0_seg0``,
        ``pressure:A:B``, ``pressure_c:OUT``, ``Vc:chamber``, ...) of a model imported with
        ``e2h.import_svzerod``, in svZeroDSolver's units (docs/svzerod-import.md)."""
        return self.foreign("svzerod", name)

    # --- tables -----------------------------------------------------------------------
    @property
    def system(self) -> dict[str, str] | None:
        """The netlist's unit system (``units:``), None for the convention (mmHg, ml, s)."""
        if self.model is not None:
            return getattr(self.model.netlist, "units", None)
        return self.stats.get("system")

    @property
    def units(self) -> dict[str, str]:
        """The unit of t, P, Q and V in this result (the netlist's system)."""
        return metrics.quantity_units(self.system)

    @property
    def ground(self) -> str | None:
        """The ground node's name, when the model is known."""
        return self.model.netlist.ground if self.model is not None else None

    def columns(self, ground: bool = True) -> list[str]:
        """Every column name, in the order of the CSV: ``t``, ``P[node]`` (ground only with
        ``ground``), ``Q[element]``, ``V[element]``."""
        nodes = [n for n in self.P if ground or n != self.ground]
        return (["t"] + [f"P[{n}]" for n in nodes] + [f"Q[{e}]" for e in self.Q]
                + [f"V[{e}]" for e in self.V])

    def column(self, name: str) -> np.ndarray:
        """The samples of one column by its name (``t``, ``P[node]``, ``Q[e]``, ``V[e]``)."""
        if name == "t":
            return np.asarray(self.t)
        unit_of(name)
        kind, key = name[0], name[2:-1]
        return metrics.quantity(self, kind, key)

    def _selected(self, columns, ground):
        if columns is None:
            return self.columns(ground)
        chosen = list(columns)
        for name in chosen:
            self.column(name)  # a clear error for a name that is not there
        return chosen if chosen[:1] == ["t"] else ["t"] + [c for c in chosen if c != "t"]

    def to_dataframe(self, columns: list[str] | None = None, ground: bool = True,
                     from_start: bool = False) -> pd.DataFrame:
        """The result as a pandas DataFrame, one row per time, columns named as in the CSV.

        ``df.attrs["units"]`` maps every column to its unit; ``df.attrs["t_start"]`` is the
        absolute time of the first row, and with ``from_start`` the ``t`` column counts from
        it (a beat from 0).
        """
        import pandas as pd  # imported when asked for: the package starts without pandas

        chosen = self._selected(columns, ground)
        data = {}
        t_start = float(self.t[0]) if len(self.t) else 0.0
        for name in chosen:
            values = np.asarray(self.column(name), dtype=float)
            data[name] = values - t_start if (name == "t" and from_start) else values
        df = pd.DataFrame(data)
        df.attrs["units"] = {name: unit_of(name, self.units) for name in chosen}
        df.attrs["t_start"] = t_start
        df.attrs["time"] = "from t_start" if from_start else "absolute"
        return df

    def to_csv(self, path_or_file: str | os.PathLike | TextIO,
               columns: list[str] | None = None, ground: bool = True,
               from_start: bool = False) -> Path | None:
        """Write the result as CSV (exact column names, 10 significant digits); to a path,
        also its sidecar :func:`meta_path` (units, absolute start time, parameters), whose
        path is returned."""
        chosen = self._selected(columns, ground)
        t_start = float(self.t[0]) if len(self.t) else 0.0
        values = [np.asarray(self.column(name), dtype=float) for name in chosen]
        if from_start:
            values[0] = values[0] - t_start
        own = not hasattr(path_or_file, "write")
        fh = open(path_or_file, "w", newline="") if own else path_or_file
        try:
            writer = csv.writer(fh)
            writer.writerow(chosen)
            for row in zip(*values):
                writer.writerow([f"{v:.10g}" for v in row])
        finally:
            if own:
                fh.close()
        if not own:
            return None
        meta = {"netlist": self.model.name if self.model is not None else None,
                "units": {name: unit_of(name, self.units) for name in chosen},
                "system": {**metrics.CONVENTION, **(self.system or {})},
                "t_start": t_start,
                "time": "from t_start" if from_start else "absolute",
                "params": {k: float(v) for k, v in self.params.items()}}
        period = getattr(self, "period", None)
        if period:
            meta["period"] = float(period)
            meta["beats"] = int(getattr(self, "beats", 0))
        side = meta_path(path_or_file)
        side.write_text(json.dumps(meta, indent=1) + "\n", encoding="utf-8")
        return side

    @classmethod
    def from_csv(cls, path: str | os.PathLike) -> Result:
        """A result read back from a CSV file that :meth:`to_csv` (``e2h-simulate``) wrote:
        its pressures, flows and volumes by name (no states, no model). Times are absolute
        again when the sidecar records the start."""
        try:
            with open(path, newline="", encoding="utf-8") as fh:
                rows = list(csv.reader(fh))
        except (OSError, UnicodeDecodeError) as exc:
            raise NetlistError(f"{path}: cannot read the CSV: {exc}") from None
        if len(rows) < 3 or not rows[0] or rows[0][0] != "t":
            raise NetlistError(f"{path}: not a result CSV: expected a header starting with 't' "
                               "and at least two rows of numbers")
        header = rows[0]
        for name in header[1:]:
            if COLUMN.match(name) is None:
                raise NetlistError(f"{path}: column {name!r} names no quantity: expected "
                                   "P[node], Q[element] or V[element]")
        try:
            data = np.array([[float(v) for v in row] for row in rows[1:] if row], dtype=float)
        except ValueError as exc:
            raise NetlistError(f"{path}: not a result CSV: {exc}") from None
        if data.shape[1] != len(header):
            raise NetlistError(f"{path}: rows do not have {len(header)} values")
        t = data[:, 0]
        params: dict[str, float] = {}
        system = None
        side = meta_path(path)
        if side.is_file():
            try:
                meta = json.loads(side.read_text(encoding="utf-8"))
            except (OSError, ValueError) as exc:
                warnings.warn(f"{side}: ignored, not readable: {exc}", stacklevel=2)
            else:
                if meta.get("time") == "from t_start":
                    t = t + float(meta.get("t_start", 0.0))
                params = {k: float(v) for k, v in meta.get("params", {}).items()}
                system = meta.get("system")
        tables: dict[str, dict[str, np.ndarray]] = {"P": {}, "Q": {}, "V": {}}
        for j, name in enumerate(header[1:], start=1):
            match = COLUMN.match(name)
            tables[match.group(1)][match.group(2)] = data[:, j]
        return cls(t, np.zeros((0, len(t))), [], tables["P"], tables["Q"], tables["V"], params,
                   {"source": os.fspath(path), "system": system})

    # --- metrics ----------------------------------------------------------------------
    def summary(self) -> Summary:
        """Mean, max and min of every node pressure, element flow and volume, and the
        metrics of every chamber with the valves found from the circuit's graph
        (:func:`e2h_netlist.metrics.chamber_valves`). Warns once
        (:class:`~e2h_netlist.metrics.NotPeriodicWarning`) if this run is not a periodic beat.
        """
        import pandas as pd

        metrics.check_periodic(self)
        change = metrics.periodic_change(self)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", metrics.NotPeriodicWarning)
            rows = metrics.summary_table(self, self.ground, self.units)
            chambers = metrics.chamber_summary(self, self.model) if self.model is not None \
                else {}
        quantities = pd.DataFrame([r[1:] for r in rows], index=[r[0] for r in rows],
                                  columns=["unit", "mean", "max", "min"])
        table = pd.DataFrame.from_dict(chambers, orient="index")
        name = self.model.name if self.model is not None else "result"
        span = (float(self.t[0]), float(self.t[-1]))
        return Summary(name, span, quantities, table,
                       change is not None and change <= metrics.PERIODIC_TOL,
                       metrics.chamber_units(self.system))
