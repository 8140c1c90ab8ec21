"""The ``rbcad`` command: a thin shell over the library.

Exit codes: 0 success, 1 a check failed, 2 bad input.
"""

from __future__ import annotations

import argparse
import sys
from typing import Sequence

from . import __version__
from .errors import RbcadError

__all__ = ["main"]


def _selfcheck(args: argparse.Namespace) -> int:
    from .selfcheck import format_table, run_checks

    checks = run_checks(args.samples)
    print(f"rbcad {__version__} kernel self-check ({args.samples} samples each; eps = 2.22e-16)")
    print(format_table(checks))
    failed = [c for c in checks if not c.ok]
    print(f"{len(checks) - len(failed)} passed, {len(failed)} failed")
    return 1 if failed else 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="rbcad", description="Exact circles as rational Bézier / NURBS curves.")
    parser.add_argument("--version", action="version", version=f"rbcad {__version__}")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND")
    check = commands.add_parser("selfcheck", help="measure the kernel on the talk's circles and print a table")
    check.add_argument("--samples", type=int, default=100_001, help="parameters per curve (default 100001)")
    check.set_defaults(run=_selfcheck)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "run", None):
        parser.print_help()
        return 2
    try:
        return int(args.run(args))
    except RbcadError as exc:
        print(f"rbcad: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
