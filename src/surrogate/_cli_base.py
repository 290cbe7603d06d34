"""What every `surrogate` subcommand's parser shares: the usage examples and the help layout."""

from __future__ import annotations

import argparse

EXAMPLES = {
    "solve": "surrogate solve --a 0.8 --h 10 --force 3 --a1 37.5 --a2 37.5 --e2 1 --plot grasp.png",
    "design": "surrogate design --object chips_can --force 3 --verify\n"
    "  surrogate design --a1 30 --a2 25 --e2 0.8 --force 2 --model models:/finray-surrogate@champion --json\n"
    "  surrogate design --object chips_can --force 3 --max-stress 4 --margin 1.3\n"
    "  surrogate design --object chips_can --force-band 1 3\n"
    "  surrogate design --object chips_can --force 3 --pareto --plot front.png",
    "export": "surrogate export --a 0.8 --h 10 finger.stl",
    "fit": "surrogate fit scan.ply   |   surrogate fit --mesh bottle.stl",
}


def _subparser(sub, name: str, text: str) -> argparse.ArgumentParser:
    """The parser of subcommand `name`: `text` is its help line and (capitalised) its description."""
    return sub.add_parser(
        name,
        help=text,
        description=text[0].upper() + text[1:] + ".",
        epilog=f"example:\n  {EXAMPLES[name]}",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
