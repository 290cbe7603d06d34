"""The `surrogate` command: one FE grasp, a design choice, CAD export and object fitting from the shell."""

from __future__ import annotations

import argparse
import os
import sys

# The subcommands live in _cli_*; their parts stay importable from here, as before they moved.
from ._cli_base import EXAMPLES
from ._cli_base import _subparser as _subparser
from ._cli_design import EDGE_OF_COLLAPSE as EDGE_OF_COLLAPSE
from ._cli_design import _design as _design
from ._cli_design import _pareto as _pareto
from ._cli_design import add_design_parser
from ._cli_files import _export as _export
from ._cli_files import _fit as _fit
from ._cli_files import add_export_parser, add_fit_parser
from ._cli_solve import _solve as _solve
from ._cli_solve import add_solve_parser
from ._version import __version__


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="surrogate",
        description="Fin-ray finger design tools: the FE grasp simulator, the surrogate's design choice, "
        "CAD export and object fitting. `surrogate COMMAND --help` lists a command's options.",
        epilog="examples:\n" + "\n".join(f"  {e.splitlines()[0]}" for e in EXAMPLES.values()),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for add in (add_solve_parser, add_design_parser, add_export_parser, add_fit_parser):
        add(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        code = args.run(args)
        sys.stdout.flush()
        return code
    except BrokenPipeError:
        # The reader closed the pipe (`surrogate solve ... --json | head`): nothing is wrong with the
        # result, so stop quietly; stdout goes to devnull so that the flush at exit cannot fail again.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1
    except ValueError as err:
        parser.exit(2, f"surrogate {args.command}: error: {err}\n")
    except OSError as err:  # an output that cannot be written (--plot, --export, export OUT)
        where = f"{err.filename}: " if err.filename else ""
        parser.exit(2, f"surrogate {args.command}: error: cannot write {where}{err.strerror or err}\n")


if __name__ == "__main__":
    sys.exit(main())
