"""Command-line entry points (CONTRACT.md section 3).

Every user-facing failure is a :class:`NetlistError`: printed as one message on stderr,
with exit status 2, never as a traceback.
"""
from __future__ import annotations

import argparse
import csv
import os
import sys
from collections.abc import Callable
from typing import TYPE_CHECKING, NoReturn, TextIO

from .errors import NetlistError

if TYPE_CHECKING:  # annotations only
    from .netlist import Netlist
    from .results import Result


def run_guarded(main: Callable[[], int | None]) -> int:
    """Run ``main()``, turning every expected failure into a message and exit status 2."""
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


class Parser(argparse.ArgumentParser):
    """argparse's parser, its own errors ending as every command's do: exit status 2."""

    def error(self, message: str) -> NoReturn:  # a short usage, then exit 2
        self.print_usage(sys.stderr)
        print(f"{self.prog}: error: {message}", file=sys.stderr)
        sys.exit(2)


def write_csv(result: Result, path_or_file: str | TextIO) -> None:
    """Every pressure, flow and volume of ``result`` as CSV, one row per time."""
    header = ["t"] + [f"P[{n}]" for n in result.P] + [f"Q[{e}]" for e in result.Q] + \
        [f"V[{e}]" for e in result.V]
    columns = [result.t] + list(result.P.values()) + list(result.Q.values()) + \
        list(result.V.values())
    own = isinstance(path_or_file, str)
    fh = open(path_or_file, "w", newline="") if own else path_or_file
    try:
        writer = csv.writer(fh)
        writer.writerow(header)
        for row in zip(*columns):
            writer.writerow(f"{v:.10g}" for v in row)
    finally:
        if own:
            fh.close()


def simulate_main(argv: list[str] | None = None) -> int:
    """e2h-simulate."""
    parser = Parser(prog="e2h-simulate",
                    description="Simulate a netlist and write every pressure, flow and volume "
                                "as CSV.")
    parser.add_argument("netlist", help="the netlist YAML file")
    parser.add_argument("--t-end", type=float, help="end time, s (default: ten periods)")
    parser.add_argument("--t0", type=float, default=0.0, help="start time, s (default 0)")
    parser.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                        help="override a parameter (repeatable)")
    parser.add_argument("--variant", help="a named parameter variant of the netlist")
    parser.add_argument("--backend", choices=("auto", "numpy", "c"), default="auto",
                        help="generated C or numpy; auto (the default): C where a compiler "
                             "is found")
    parser.add_argument("--method", choices=("auto", "BDF", "LSODA", "Radau", "CVODE"),
                        default="auto",
                        help="SUNDIALS CVODE (compiled, on the C backend), or scipy's BDF, "
                             "LSODA or Radau; auto (the default): CVODE where it can run, "
                             "else BDF")
    parser.add_argument("--rtol", type=float, default=1e-8)
    parser.add_argument("--atol", type=float, default=1e-8)
    parser.add_argument("--periodic", action="store_true",
                        help="write one whole beat at the periodic steady state instead")
    parser.add_argument("--tol", type=float, default=1e-6,
                        help="periodic steady state tolerance (with --periodic)")
    parser.add_argument("--max-beats", type=int, default=None,
                        help="give up the periodic steady state after this many beats "
                             "(with --periodic; default: the library's)")
    parser.add_argument("-o", "--output", help="CSV file to write (default: standard output)")
    args = parser.parse_args(argv)

    def main():
        from . import compile as compile_model
        from .netlist import load
        from .solve import parse_assignment

        net = load(args.netlist)
        params = variant_parameters(net, args.variant)
        for item in args.set:
            name, value = parse_assignment(item)
            params[name] = value
        model = compile_model(net, backend=args.backend)
        method = model.method_for(args.method)
        path = f"{model.backend} backend, {method}"
        if args.periodic:
            def progress(beats, change):
                print(f"beat {beats}: relative change {change:.2e}", file=sys.stderr)
            options = {} if args.max_beats is None else {"max_beats": args.max_beats}
            result = model.periodic_steady_state(params=params, tol=args.tol, rtol=args.rtol,
                                                 atol=args.atol, method=method,
                                                 progress=progress, **options)
            print(f"periodic steady state after {result.beats} beats ({path})", file=sys.stderr)
        else:
            if args.t_end is None and net.period is None:
                raise NetlistError(f"{args.netlist}: --t-end is required: the netlist has no "
                                   "period")
            result = model.simulate(t_end=args.t_end, t0=args.t0, params=params,
                                    rtol=args.rtol, atol=args.atol, method=method)
        if args.output:
            write_csv(result, args.output)
            print(f"wrote {len(result.t)} rows to {args.output} ({path})", file=sys.stderr)
        else:
            write_csv(result, sys.stdout)
            print(f"{model.name}: {path}", file=sys.stderr)

    return run_guarded(main)


def variant_parameters(net: Netlist, variant: str | None) -> dict[str, float]:
    """The overrides of the named variant of ``net`` (none for None), or a clear error."""
    if variant is None:
        return {}
    if variant not in net.variants:
        known = ", ".join(net.variants) or "none"
        raise NetlistError(f"{net.file}: no variant {variant!r} (variants: {known})")
    return dict(net.variants[variant].parameters)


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
        from .netlist import load

        net = load(args.netlist)
        written = write_codegen(net, args.output, backend=args.backend)
        print(f"{net.name}: {len(written.states)} states: {', '.join(written.states)}")
        for path in written.files:
            print(f"wrote {path}")

    return run_guarded(main)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(simulate_main())
