"""``e2h-calibrate CALIB.yaml [-o DIR] [--write-variant NAME] [--workers N]``.

Fits a calibration file, prints the fitted values with their 95 % intervals, the
residuals and every warning, writes report.md, the figures and the restart state into
DIR, and with ``--write-variant NAME`` adds the fitted ``variants:`` entry to the netlist
file (as text: its comments stay). Running it again on the same DIR restarts the fit from
the last iterate saved there (``--fresh``: from the file's start values). Bad input is one
located message and exit status 2; a fit that fails or does not converge exits 1 and says
why (what it found is still reported); an interrupted fit exits 130.
"""
from __future__ import annotations

import sys
import time
from pathlib import Path
from typing import Any

from ..cli import Parser, run_guarded
from ..errors import NetlistError
from . import spec as specs
from .fit import CalibrationFailed, calibrate


def _say(message: str) -> None:
    print(message, file=sys.stderr, flush=True)


def summary(result: Any) -> str:
    """The result as the command prints it."""
    lines = [f"{result.calibration.name}: {'converged' if result.success else 'NOT converged'}"
             f" ({result.message}); {result.evaluations} evaluations, "
             f"{result.seconds:.2f} s on {result.workers} worker(s)", "",
             f"{'parameter':<16} {'fitted':>13} {'sd':>10}   95 % interval"]
    for _, r in result.parameters.iterrows():
        lines.append(f"{r['parameter']:<16} {r['value']:>13.6g} {r['sd']:>10.3g}   "
                     f"[{r['low']:.6g}, {r['high']:.6g}]" + (f"  at {r['at_bound']} bound"
                                                             if r["at_bound"] else ""))
    lines += ["", f"{'target':<44} {'measured':>11} {'fitted':>11} {'resid/sd':>9}"]
    for _, r in result.residuals.iterrows():
        if r["kind"] == "waveform":
            lines.append(f"{r['label'][:44]:<44} {'':>11} {'':>11} {r['residual_sd']:>9.3g}"
                         " (rms)")
        else:
            lines.append(f"{r['label'][:44]:<44} {r['value']:>11.6g} {r['fitted']:>11.6g} "
                         f"{r['residual_sd']:>9.3g}")
    lines.append(f"chi-square {result.chi2:.4g} on {result.dof} degrees of freedom")
    for w in result.warnings:
        lines.append(f"warning: {w}")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = Parser(prog="e2h-calibrate",
                    description="Fit a netlist's free parameters to measured targets (outputs "
                                "over the periodic beat, parameters, waveforms) by weighted "
                                "least squares; report.md, figures and the restart state go "
                                "into DIR.")
    parser.add_argument("calibration", help="the calibration file (YAML)")
    parser.add_argument("-o", "--output-dir", metavar="DIR",
                        help="where the results go (default out/<calibration name>); a second "
                             "run on the same DIR restarts from its last iterate")
    parser.add_argument("--write-variant", metavar="NAME",
                        help="add the fitted parameters to the netlist file as variants: NAME "
                             "(replacing an entry of that name; comments are kept)")
    parser.add_argument("--workers", type=int, metavar="N",
                        help="worker processes on this machine (default: one per core)")
    parser.add_argument("--fresh", action="store_true",
                        help="start from the file's start values, not from the saved iterate")
    parser.add_argument("--quiet", action="store_true", help="no line per iterate")
    args = parser.parse_args(argv)
    if args.workers is not None and args.workers < 1:
        parser.error(f"--workers must be at least 1, got {args.workers}")

    def body() -> int:
        cal = specs.load(args.calibration)
        if args.write_variant is not None and not specs.study_spec.NAME_RE.match(
                args.write_variant):
            raise NetlistError(f"--write-variant {args.write_variant!r} is not a valid name "
                               "(letters, digits and _, starting with a letter)")
        directory = Path(args.output_dir or Path("out") / cal.name)
        started = time.perf_counter()
        try:
            result = calibrate(args.calibration, workers=args.workers, output_dir=directory,
                               restart=not args.fresh, progress=None if args.quiet else _say)
        except CalibrationFailed as exc:
            _say(f"error: {exc}")
            return 1
        except KeyboardInterrupt:
            _say(f"interrupted: the last iterate is saved in {directory}; run the same command "
                 "again to restart from it")
            raise
        if result.restarted_from is not None:
            _say(f"restarted from iterate {result.restarted_from} saved in {directory} "
                 "(--fresh starts over)")
        print(summary(result))
        print(f"\nreport: {result.report}  ({time.perf_counter() - started:.1f} s in all)")
        print("\nvariants: entry:\n" + result.variant(args.write_variant))
        if args.write_variant is not None:
            path = result.write_variant(args.write_variant)
            print(f"wrote variant {args.write_variant!r} into {path}")
        return 0 if result.success else 1

    return run_guarded(body)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
