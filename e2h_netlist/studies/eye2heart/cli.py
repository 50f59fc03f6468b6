"""The Eye2Heart commands: e2h-validate, e2h-scenarios and e2h-reproduction.

- ``e2h-validate``: the paper's validation tables (paper, this model, clinical range) and
  its figures (Wiggers diagram, PV loops, CRA/CRV flows) at the periodic steady state.
- ``e2h-scenarios``: scenarios A, B, C of docs/eye2heart-model.md §9, one run per processor at a
  time (``--workers``), the paper's tables beside ours, and the scenario figures.
- ``e2h-reproduction``: writes docs/reproduction.md, the paper's numbers against ours for
  the default and the H1 parameter sets, with the reason wherever they differ
  (``python -m e2h_netlist.studies.eye2heart.cli`` runs it too).

Results go to stdout, progress to stderr; errors are one message and exit status 2.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from ...cli import Parser, run_guarded, variant_parameters
from ...compiler import compile as compile_model
from ...metrics import compute
from ...netlist import load
from ...runs import default_workers
from . import model as study
from . import scenarios as scen
from .figures import scenario_figures, validation_figures
from .report import reproduction_markdown, scenario_text, transient_evidence, validation_text


# --- progress -----------------------------------------------------------------------------------

def _say(message):
    print(message, file=sys.stderr, flush=True)


def _beat_progress(label):
    """A periodic_steady_state progress callback: one updating line on a terminal."""
    tty = sys.stderr.isatty()

    def progress(beats, change):
        if tty:
            print(f"\r{label}: beat {beats}, relative change {change:.2e}   ", end="",
                  file=sys.stderr, flush=True)
        else:
            _say(f"{label}: beat {beats}, relative change {change:.2e}")
    return progress


def _end_progress_line():
    if sys.stderr.isatty():
        print(file=sys.stderr)


# --- e2h-validate ---------------------------------------------------------------------------------

def _common_options(parser):
    parser.add_argument("--variant", help="a named parameter variant of the netlist (e.g. H1)")
    parser.add_argument("--netlist", default=str(study.NETLIST),
                        help="the Eye2Heart netlist (default: %(default)s)")
    parser.add_argument("--tol", type=float, default=1e-6,
                        help="periodic steady state: relative change of the beat-start state "
                             "(default %(default)g)")
    _backend_option(parser)


def _backend_option(parser):
    parser.add_argument("--backend", choices=("numpy", "c"), default="c",
                        help="generated code to run (default %(default)s; without a C "
                             "compiler, numpy with a warning)")


def _workers_option(parser):
    parser.add_argument("--workers", type=_positive_int, default=None,
                        help="parallel runs (default: one per processor, "
                             f"{default_workers()} here)")


def _positive_int(text):
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a positive whole number, got {text!r}")
    return value


def _list(paths, started):
    print("\nFigures:")
    for p in paths:
        print(f"  {p}")
    _say(f"done in {time.perf_counter() - started:.1f} s")


def _describe(net, variant):
    if variant is None:
        return f"default parameters of {net.file or net.name}"
    v = net.variants[variant]
    sets = ", ".join(f"{k} = {val:g}" for k, val in v.parameters.items())
    return f"variant {variant} of {net.file or net.name} ({sets})"


def validate_main(argv: list[str] | None = None) -> int:
    """e2h-validate."""
    parser = Parser(prog="e2h-validate",
                    description="Eye2Heart validation: the paper's cardiovascular and ocular "
                                "tables (paper, this model, clinical range) at the periodic "
                                "steady state, and its figures.")
    _common_options(parser)
    parser.add_argument("-o", "--output-dir", default="out/validation",
                        help="where the figures go (default %(default)s)")
    args = parser.parse_args(argv)

    def main():
        started = time.perf_counter()
        net = load(args.netlist)
        params = variant_parameters(net, args.variant)
        _say(f"compiling {args.netlist}")
        model = compile_model(net, backend=args.backend)
        _say(f"{len(model.states)} states ({model.backend} backend); iterating beats to the "
             f"periodic steady state (tol {args.tol:g})")
        beat = model.periodic_steady_state(params=params, tol=args.tol,
                                           progress=_beat_progress("periodic steady state"))
        _end_progress_line()
        metrics = compute(beat, model, study.METRICS)
        print(f"Eye2Heart validation, {_describe(net, args.variant)}")
        print(f"Periodic steady state after {beat.beats} beats (relative change "
              f"{beat.change:.1e} < {args.tol:g}); every value below is over the beat "
              f"[{beat.t[0]:.2f}, {beat.t[-1]:.2f}] s.")
        print("The paper's values include its start-up transient, and its retina uses other "
              "venous-outflow\nresistances than it prints (docs/eye2heart-model.md §8); "
              "each row says whether it agrees (within 1 %)\nor names the known reason it "
              "differs, explained in docs/reproduction.md under that name.\n")
        print(validation_text(metrics))
        _say("drawing the figures")
        _list(validation_figures(beat, model, args.output_dir, suffix=args.variant or ""),
              started)

    return run_guarded(main)


# --- e2h-scenarios --------------------------------------------------------------------------------

def scenarios_main(argv: list[str] | None = None) -> int:
    """e2h-scenarios."""
    parser = Parser(prog="e2h-scenarios",
                    description="Eye2Heart scenarios A (IOP), B (E_LS) and C (both): the "
                                "paper's tables beside this model's, and the figures.")
    parser.add_argument("--scenario", choices=("A", "B", "C", "all"), default="all",
                        help="which scenario to run (default all; C contains A and B)")
    _common_options(parser)
    parser.add_argument("-o", "--output-dir", default="out/scenarios",
                        help="where the figures go (default %(default)s)")
    _workers_option(parser)
    args = parser.parse_args(argv)

    def main():
        started = time.perf_counter()
        net = load(args.netlist)
        variant_parameters(net, args.variant)  # an unknown variant: the netlist's message
        names = ["A", "B", "C"] if args.scenario == "all" else [args.scenario]
        _say(f"running the study file of scenario {'C' if len(names) > 1 else names[0]} "
             f"({net.name}, tol {args.tol:g}); each worker compiles the netlist once")
        runs = scen.run_scenarios(names, args.netlist, args.variant, args.workers, args.tol,
                                  args.backend)
        print(f"Eye2Heart scenarios, {_describe(net, args.variant)}; every value is over one "
              "beat at the periodic steady state.\nThe paper's values include its start-up "
              "transient (docs/eye2heart-model.md §8).\n")
        print("\n\n".join(scenario_text(name, runs) for name in names))
        _say("drawing the figures")
        _list(scenario_figures(runs, args.output_dir, suffix=args.variant or ""), started)

    return run_guarded(main)


# --- e2h-reproduction -----------------------------------------------------------------------------

def reproduction_main(argv: list[str] | None = None) -> int:
    """e2h-reproduction."""
    parser = Parser(prog="e2h-reproduction",
                    description="Write docs/reproduction.md: the paper's numbers against "
                                "this model's for the default and the H1 parameter sets, "
                                "with the reason for every difference.")
    parser.add_argument("--netlist", default=str(study.NETLIST),
                        help="the Eye2Heart netlist (default: %(default)s)")
    parser.add_argument("--tol", type=float, default=1e-6,
                        help="periodic steady state tolerance (default %(default)g)")
    _workers_option(parser)
    _backend_option(parser)
    parser.add_argument("-o", "--output", default="docs/reproduction.md",
                        help="the Markdown file to write (default %(default)s)")
    args = parser.parse_args(argv)

    def main():
        started = time.perf_counter()
        net = load(args.netlist)
        sets = [("Default", None)] + [(f"Variant {v}", v) for v in net.variants]
        grid = list(scen.SCENARIOS["C"]["points"])
        results = {}
        for label, variant in sets:
            results[label] = scen.run_points(args.netlist, grid,
                                             variant_parameters(net, variant), args.workers,
                                             args.tol, args.backend, label=f"{label}: ")
        _say("the start-up transient of the default set")
        evidence = transient_evidence(compile_model(net, backend=args.backend), {})
        text = reproduction_markdown(net, sets, results, evidence, args.tol)
        path = Path(args.output)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text, encoding="utf-8")
        print(f"wrote {path}")
        _say(f"done in {time.perf_counter() - started:.1f} s")

    return run_guarded(main)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(reproduction_main())
