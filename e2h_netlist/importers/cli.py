"""``e2h-import svzerod CONFIG.json [-o NETLIST.yaml] [--units mmHg] [--names NAMES.csv]``.

Writes the netlist translated from another tool's model (standard output without ``-o``) and,
with ``--names``, how that tool names each result beside our name for it. Errors are one
message and exit status 2, as for every command (README, "Commands").
"""
from __future__ import annotations

import csv
import sys

from ..cli import Parser, run_guarded
from ..errors import NetlistError


def main(argv=None):
    parser = Parser(prog="e2h-import",
                     description="Translate a model of another 0D tool into a netlist.")
    sub = parser.add_subparsers(dest="tool", required=True)
    svz = sub.add_parser("svzerod", help="an svZeroDSolver configuration (JSON)")
    svz.add_argument("config", help="the svZeroDSolver configuration file")
    svz.add_argument("-o", "--output", help="netlist YAML to write (default: standard output)")
    svz.add_argument("--units", choices=("cgs", "mmHg"), default="cgs",
                     help="the netlist's unit system: cgs (svZeroDSolver's, kept as it is; "
                          "the default) or mmHg (mmHg, ml, s)")
    svz.add_argument("--names", metavar="FILE.csv",
                     help="also write svZeroDSolver's result names and ours, one per row")
    args = parser.parse_args(argv)

    def run():
        from .svzerod import import_svzerod

        imp = import_svzerod(args.config, units=args.units)
        text = imp.yaml()
        if args.output:
            with open(args.output, "w", encoding="utf-8") as fh:
                fh.write(text)
            print(f"wrote {args.output}: {len(imp.mapping['elements'])} elements",
                  file=sys.stderr)
        else:
            sys.stdout.write(text)
        if args.names:
            with open(args.names, "w", newline="", encoding="utf-8") as fh:
                writer = csv.writer(fh, lineterminator="\n")
                writer.writerow(["svzerod", "netlist"])
                writer.writerows(imp.names.rows())
            print(f"wrote {args.names}: {len(imp.names)} result names", file=sys.stderr)
        try:  # the netlist is the contract's; say so when this core cannot run it yet
            imp.netlist
        except NetlistError as exc:
            print(f"note: this version cannot run the netlist yet: {exc}", file=sys.stderr)

    return run_guarded(run)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
