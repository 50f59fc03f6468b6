"""Command-line entry points: e2h-simulate, e2h-compile, e2h-plot and e2h-draw.

The commands and their CSV are described in ``docs/netlist-format.md`` and the README.
Every user-facing failure is a :class:`NetlistError`: printed as one message on stderr,
with exit status 2, never as a traceback; a warning is one ``warning:`` line.

Start-up is kept short: this module imports only the standard library and the error types,
and the package's heavy parts (numpy, scipy, sympy, the compiler, pandas, matplotlib) are
imported inside the command that needs them, once its arguments are read, so that
``--help`` and a mistyped option answer at once (bench/bench_startup.py measures it).

CSV columns keep the names ``t``, ``P[node]``, ``Q[element]``, ``V[element]`` exactly; the
units, the absolute start time of a beat written from t = 0 and the parameters go into the
sidecar ``FILE.meta.json`` (:func:`e2h_netlist.results.meta_path`).
"""
from __future__ import annotations

import argparse
import itertools
import os
import sys
import warnings
from collections.abc import Callable
from typing import TYPE_CHECKING, Any, NoReturn

from .errors import NetlistError

if TYPE_CHECKING:  # annotations only
    from .netlist import Netlist
    from .results import Result
    from .solve import Model

METHOD_CHOICES = ("BDF", "LSODA", "Radau", "CVODE")


def _one_line_warning(message, category, filename, lineno, file=None, line=None):
    print(f"warning: {message}", file=sys.stderr if file is None else file)


def run_guarded(main: Callable[[], int | None]) -> int:
    """Run ``main()``, turning every expected failure into a message and exit status 2,
    and every warning into one ``warning:`` line (no source line)."""
    shown = warnings.showwarning
    warnings.showwarning = _one_line_warning
    try:
        return main() or 0
    except NetlistError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except (OSError, MemoryError, RecursionError) as exc:
        print(f"error: {type(exc).__name__}: {exc}", file=sys.stderr)
        return 2
    except Exception as exc:  # a bug of ours: still one message, never a traceback
        if os.environ.get("E2H_TRACEBACK"):
            raise
        print(f"error: internal error (please report it; E2H_TRACEBACK=1 shows where): "
              f"{type(exc).__name__}: {exc}", file=sys.stderr)
        return 2
    finally:
        warnings.showwarning = shown


class Parser(argparse.ArgumentParser):
    """argparse's parser, its own errors ending as every command's do: exit status 2."""

    def error(self, message: str) -> NoReturn:  # a short usage, then exit 2
        self.print_usage(sys.stderr)
        print(f"{self.prog}: error: {message}", file=sys.stderr)
        sys.exit(2)


# --- --set: one value, or a sweep ------------------------------------------------------

def parse_setting(text: str) -> tuple[str, list[float]]:
    """``NAME=VALUE`` (one value) or ``NAME=START:STOP:N`` (N values, evenly spaced, both
    ends included) from ``--set``."""
    from .solve import parse_assignment

    name, sep, value = text.partition("=")
    parts = value.split(":")
    if sep and len(parts) == 3:
        name = name.strip()
        start = parse_assignment(f"{name}={parts[0]}")[1]
        stop = parse_assignment(f"{name}={parts[1]}")[1]
        try:
            n = int(parts[2])
        except ValueError:
            n = 0
        if n < 2:
            raise NetlistError(f"--set {name}: a sweep is START:STOP:N with N >= 2 values, "
                               f"got {value!r}")
        return name, [start + (stop - start) * k / (n - 1) for k in range(n)]
    if sep and len(parts) != 1:
        raise NetlistError(f"--set {name.strip()}: expected NAME=VALUE or NAME=START:STOP:N, "
                           f"got {text!r}")
    name, number = parse_assignment(text)
    return name, [number]


def variant_parameters(net: Netlist, variant: str | None) -> dict[str, float]:
    """The overrides of the named variant of ``net`` (none for None), or a clear error."""
    if variant is None:
        return {}
    if variant not in net.variants:
        known = ", ".join(net.variants) or "none"
        raise NetlistError(f"{net.file}: no variant {variant!r} (variants: {known})")
    return dict(net.variants[variant].parameters)


def _outputs(text: str | None) -> list[str] | None:
    if not text:
        return None
    return [name.strip() for name in text.split(",") if name.strip()]


def sample_times(t0: float, t_end: float, dt: float | None, points: int | None) -> Any:
    """The output times ``--dt`` or ``--points`` ask for over [t0, t_end] (None: the
    solver's own steps)."""
    import numpy as np

    if dt is not None:
        if not dt > 0:
            raise NetlistError(f"--dt must be positive, got {dt:g}")
        n = int(np.floor((t_end - t0) / dt * (1 + 1e-12))) + 1
        return np.minimum(t0 + dt * np.arange(n), t_end)
    if points is not None:
        if points < 2:
            raise NetlistError(f"--points must be at least 2, got {points}")
        return np.linspace(t0, t_end, points)
    return None


class _BeatProgress:
    """The periodic-steady-state search's progress: one line rewritten in place on a
    terminal, nothing (but the final line) in a log or a pipe."""

    def __init__(self) -> None:
        self.live = sys.stderr.isatty()
        self.shown = False

    def __call__(self, beats: int, change: float) -> None:
        if self.live:
            print(f"\rbeat {beats}: relative change {change:.2e}   ", end="", file=sys.stderr,
                  flush=True)
            self.shown = True

    def done(self) -> None:
        if self.shown:
            print("\r" + " " * 60 + "\r", end="", file=sys.stderr, flush=True)
            self.shown = False


def periodic_beat(model: Model, **options: Any) -> Result:
    """``model.periodic_steady_state(**options)`` with its progress on one line."""
    progress = _BeatProgress()
    try:
        return model.periodic_steady_state(progress=progress, **options)
    finally:
        progress.done()


def _run(model: Model, args: argparse.Namespace, params: dict[str, float], t_eval: bool = True
         ) -> Result:
    """One run as the options say: a periodic beat (sampled as asked) or a simulation."""
    if args.periodic:
        options = {} if getattr(args, "max_beats", None) is None else \
            {"max_beats": args.max_beats}
        beat = periodic_beat(model, params=params, tol=args.tol, rtol=args.rtol,
                             atol=args.atol, method=args.method, max_order=args.max_order,
                             **options)
        times = sample_times(float(beat.t[0]), float(beat.t[-1]), args.dt, args.points) \
            if t_eval else None
        if times is None:
            return beat
        # the beat again from its own start state, sampled as asked: exact, not interpolated
        sampled = model.simulate(t0=float(beat.t[0]), t_end=float(beat.t[-1]),
                                 y0=beat.state_at(0), params=params, t_eval=times,
                                 rtol=args.rtol, atol=args.atol, method=args.method,
                                 max_order=args.max_order)
        beat.t, beat.y, beat.P, beat.Q, beat.V = (sampled.t, sampled.y, sampled.P, sampled.Q,
                                                  sampled.V)
        return beat
    t_end = args.t_end
    if t_end is None:
        period = model.netlist.period_value(model.netlist.resolve_parameters(params))
        if period is None:
            raise NetlistError(f"{args.netlist}: --t-end is required: the netlist has no "
                               "period")
        t_end = args.t0 + 10 * period
    times = sample_times(args.t0, t_end, args.dt, args.points) if t_eval else None
    return model.simulate(t_end=t_end, t0=args.t0, params=params, rtol=args.rtol,
                          atol=args.atol, method=args.method, t_eval=times,
                          max_order=args.max_order)


def _sweep_table(model: Model, args: argparse.Namespace, base: dict[str, float],
                 sweeps: dict[str, list[float]], outputs: list[str] | None):
    """One row per combination of the swept values: the values, then the summary (the mean
    of every node pressure and every chamber's metrics, or the mean, max and min of
    ``outputs``)."""
    import pandas as pd

    rows = []
    names = list(sweeps)
    for combo in itertools.product(*(sweeps[n] for n in names)):
        params = dict(base, **dict(zip(names, combo)))
        summary = _run(model, args, params, t_eval=False).summary()
        row: dict[str, Any] = dict(zip(names, combo))
        if outputs:
            for name in outputs:
                if name not in summary.quantities.index:
                    raise NetlistError(f"--outputs: no {name!r} in the results (e.g. "
                                       f"{', '.join(summary.quantities.index[:4])}, ...)")
                for stat in ("mean", "max", "min"):
                    row[f"{stat} {name}"] = float(summary.quantities.loc[name, stat])
        else:
            for name, values in summary.quantities.iterrows():
                if name.startswith("P["):
                    row[f"mean {name}"] = float(values["mean"])
            for chamber, values in summary.chambers.iterrows():
                for key in ("EDV", "ESV", "SV", "CO", "EF"):
                    row[f"{chamber} {key}"] = float(values[key])
        rows.append(row)
        print(f"run {len(rows)}: " + ", ".join(f"{n} = {v:g}" for n, v in zip(names, combo)),
              file=sys.stderr)
    return pd.DataFrame(rows)


def simulate_main(argv: list[str] | None = None) -> int:
    """e2h-simulate."""
    parser = Parser(prog="e2h-simulate",
                    description="Simulate a netlist and write every pressure, flow and volume "
                                "as CSV (columns t, P[node], Q[element], V[element]; units "
                                "mmHg, ml/s, ml, s in FILE.meta.json beside -o FILE.csv).")
    parser.add_argument("netlist", help="the netlist YAML file")
    parser.add_argument("--t-end", type=float, help="end time, s (default: ten periods)")
    parser.add_argument("--t0", type=float, default=0.0, help="start time, s (default 0)")
    parser.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                        help="override a parameter (repeatable); NAME=START:STOP:N sweeps it "
                             "over N values and prints a table of summaries")
    parser.add_argument("--variant", help="a named parameter variant of the netlist")
    parser.add_argument("--backend", choices=("auto", "numpy", "c"), default="auto",
                        help="generated C or numpy; auto (the default): C where a compiler "
                             "is found")
    parser.add_argument("--method", choices=("auto",) + METHOD_CHOICES, default="auto",
                        help="SUNDIALS CVODE (compiled, on the C backend), or scipy's BDF, "
                             "LSODA or Radau; auto (the default): CVODE where it can run, "
                             "else BDF")
    parser.add_argument("--rtol", type=float, default=1e-8)
    parser.add_argument("--atol", type=float, default=1e-8)
    parser.add_argument("--max-order", type=int, choices=range(1, 6), metavar="{1..5}",
                        help="CVODE's highest BDF order (default: chosen by the run, CVODE's "
                             "own or 2, by whole periods; see docs/events.md)")
    parser.add_argument("--periodic", action="store_true",
                        help="one whole beat at the periodic steady state instead, its times "
                             "from 0 (the absolute start in FILE.meta.json)")
    parser.add_argument("--tol", type=float, default=1e-6,
                        help="periodic steady state tolerance (with --periodic)")
    parser.add_argument("--max-beats", type=int, default=None,
                        help="give up the periodic steady state after this many beats "
                             "(with --periodic; default: the library's)")
    sampling = parser.add_mutually_exclusive_group()
    sampling.add_argument("--dt", type=float, help="write a row every DT seconds (default: "
                                                   "the solver's own steps)")
    sampling.add_argument("--points", type=int, metavar="N",
                          help="write N evenly spaced rows, both ends included")
    parser.add_argument("--outputs", metavar="P[node],Q[element],...",
                        help="the columns to write, by name (default: all)")
    parser.add_argument("--ground", action="store_true",
                        help="write the ground node's pressure column too (always 0)")
    parser.add_argument("--summary", action="store_true",
                        help="print the mean, max and min of every quantity and every "
                             "chamber's metrics (and write the CSV only with -o)")
    parser.add_argument("-o", "--output", help="CSV file to write (default: standard output)")
    args = parser.parse_args(argv)

    def main():
        from .compiler import compile as compile_model
        from .compiler import read

        net = read(args.netlist)
        params = variant_parameters(net, args.variant)
        sweeps: dict[str, list[float]] = {}
        for item in args.set:
            name, values = parse_setting(item)
            if len(values) == 1:
                params[name] = values[0]
            else:
                sweeps[name] = values
        net.resolve_parameters({**params, **{n: v[0] for n, v in sweeps.items()}})
        model = compile_model(net, backend=args.backend)
        args.method = model.method_for(args.method)  # said with the result: the path taken
        args.path = f"{model.backend} backend, {args.method}"
        outputs = _outputs(args.outputs)
        if sweeps:
            table = _sweep_table(model, args, params, sweeps, outputs)
            if args.output:
                table.to_csv(args.output, index=False, float_format="%.10g")
                print(f"wrote {len(table)} rows to {args.output}", file=sys.stderr)
            else:
                print(table.to_string(index=False, float_format=lambda v: f"{v:.6g}"))
            return
        result = _run(model, args, params)
        if args.periodic:
            print(f"periodic steady state after {result.beats} beats (t = "
                  f"{float(result.t[0]):.6g} to {float(result.t[-1]):.6g} s, written from 0)",
                  file=sys.stderr)
        if args.summary:
            print(result.summary())
        if args.output:
            side = result.to_csv(args.output, columns=outputs, ground=args.ground,
                                 from_start=args.periodic)
            print(f"wrote {len(result.t)} rows to {args.output} (units in {side}; "
                  f"{args.path})", file=sys.stderr)
        elif not args.summary:
            result.to_csv(sys.stdout, columns=outputs, ground=args.ground,
                          from_start=args.periodic)

    return run_guarded(main)


def compile_main(argv: list[str] | None = None) -> int:
    """e2h-compile."""
    parser = Parser(prog="e2h-compile",
                    description="Generate the solver for a netlist: C source and header, a "
                                "standalone numpy module and the sheet of its equations.")
    parser.add_argument("netlist", help="the netlist YAML file")
    parser.add_argument("--backend", choices=("numpy", "c"), default="c",
                        help="the backend to build and check (default c)")
    parser.add_argument("-o", "--output", metavar="DIR",
                        help="output directory (default codegen/<name>/)")
    args = parser.parse_args(argv)

    def main():
        from .codegen.writer import write_codegen
        from .compiler import load

        net = load(args.netlist)
        written = write_codegen(net, args.output, backend=args.backend)
        print(f"{net.name}: {len(written.states)} states: {', '.join(written.states)}")
        for path in written.files:
            print(f"wrote {path}")

    return run_guarded(main)


PLOT_KINDS = ("wiggers", "pv_loops", "pressures", "flows", "volumes")
MOST_LINES = 10  # waveforms drawn on one axis by default; name more with --quantities


def plot_main(argv: list[str] | None = None) -> int:
    """e2h-plot."""
    parser = Parser(prog="e2h-plot",
                    description="Figures of a result: a CSV that e2h-simulate wrote, or a "
                                "netlist (run to its periodic steady state if it has a period, "
                                "else simulated for --t-end). Wiggers diagram and PV loops of "
                                "every chamber (valves found from the circuit), and waveforms.")
    parser.add_argument("input", help="RESULT.csv or NETLIST.yaml")
    parser.add_argument("--netlist", help="with a CSV: the netlist it came from, for the "
                                          "Wiggers diagram and the PV loops")
    parser.add_argument("-o", "--output", metavar="DIR", default="plots",
                        help="directory for the PNG files (default %(default)s)")
    parser.add_argument("--kinds", default=",".join(PLOT_KINDS),
                        help="which figures, comma-separated (default %(default)s)")
    parser.add_argument("--quantities", metavar="P[node],Q[element],...",
                        help="draw these on one axis (quantities.png) instead of the "
                             "pressures, flows and volumes figures")
    parser.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                        help="override a parameter of the netlist (repeatable)")
    parser.add_argument("--t-end", type=float, help="end time of a netlist without a period")
    args = parser.parse_args(argv)
    kinds = [k.strip() for k in args.kinds.split(",") if k.strip()]
    unknown = sorted(set(kinds) - set(PLOT_KINDS))
    if unknown:
        parser.error(f"unknown figure {unknown[0]!r} (one of: {', '.join(PLOT_KINDS)})")

    def main():
        from pathlib import Path

        from . import plots
        from .compiler import load
        from .results import Result
        from .solve import parse_assignment

        outdir = Path(args.output)
        graph = None
        if args.input.lower().endswith(".csv"):
            result = Result.from_csv(args.input)
            if args.netlist:
                graph = load(args.netlist)
            time_label = "time (s)"
        else:
            from .compiler import compile as compile_model

            net = load(args.input)
            params = dict(parse_assignment(item) for item in args.set)
            model = compile_model(net)
            if net.period is not None:
                result = periodic_beat(model, params=params)
                time_label = "time from the start of the beat (s)"
            else:
                if args.t_end is None:
                    raise NetlistError(f"{args.input}: --t-end is required: the netlist has "
                                       "no period")
                result = model.simulate(t_end=args.t_end, params=params)
                time_label = "time (s)"
            graph = net
        written = []
        chambers = bool(graph is not None and plots.heart_quantities(graph).loops)
        if "wiggers" in kinds and chambers:
            plots.wiggers(result, outdir / "wiggers.png", netlist=graph, time_label=time_label)
            written.append("wiggers.png")
        if "pv_loops" in kinds and chambers:
            plots.pv_loops(result, outdir / "pv_loops.png", netlist=graph)
            written.append("pv_loops.png")
        ground = graph.ground if graph is not None else None
        if args.quantities:
            plots.waveforms(result, outdir / "quantities.png", _outputs(args.quantities),
                            time_label=time_label)
            written.append("quantities.png")
        else:
            tables = {"pressures": ("P", [n for n in result.P if n != ground]),
                      "flows": ("Q", list(result.Q)), "volumes": ("V", list(result.V))}
            for kind, (letter, keys) in tables.items():
                if kind not in kinds or not keys:
                    continue
                names = [f"{letter}[{k}]" for k in keys]
                title = None
                if len(names) > MOST_LINES:
                    title = (f"{names[0][0]}: the first {MOST_LINES} of {len(names)} "
                             "(name others with --quantities)")
                    names = names[:MOST_LINES]
                plots.waveforms(result, outdir / f"{kind}.png", names, title=title,
                                time_label=time_label)
                written.append(f"{kind}.png")
        for name in written:
            print(f"wrote {outdir / name}", file=sys.stderr)
        if not written:
            raise NetlistError("nothing to draw with these options")

    return run_guarded(main)


def draw_main(argv: list[str] | None = None) -> int:
    """e2h-draw."""
    parser = Parser(prog="e2h-draw",
                    description="A picture of a netlist's circuit: a schematic with element "
                                "symbols for a small circuit, a laid-out graph for a big one.")
    parser.add_argument("netlist", help="the netlist YAML file")
    parser.add_argument("-o", "--output", default=None,
                        help="the picture to write, .svg or .png (default <name>.svg)")
    parser.add_argument("--style", choices=("auto", "schematic", "graph"), default="auto",
                        help="schematic, graph, or by size (default %(default)s)")
    args = parser.parse_args(argv)

    def main():
        from .draw import draw
        from .compiler import load

        net = load(args.netlist)
        path = args.output or f"{net.name}.svg"
        style = draw(net, path, style=args.style)
        print(f"wrote {path} ({style})", file=sys.stderr)

    return run_guarded(main)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(simulate_main())
