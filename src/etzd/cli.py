"""The ``etzd`` command line."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from . import __version__
from .errors import EtzdError

__all__ = ["main"]


def _load_platform(path: str | None):
    from .geometry import StewartPlatform

    return StewartPlatform.default() if path is None else StewartPlatform.from_toml(path)


def _cmd_describe(args: argparse.Namespace) -> int:
    platform = _load_platform(args.platform)
    print(platform.describe())
    print("home leg lengths (m): " + ", ".join(f"{x:.9f}" for x in platform.home_leg_lengths))
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="etzd",
        description="ZD and ETZD motion control of Stewart platforms (reproduction and extension of the ETZD paper).",
    )
    parser.add_argument("--version", action="version", version=f"etzd {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    describe = sub.add_parser("describe", help="print a platform's geometry and home leg lengths")
    describe.add_argument("--platform", metavar="TOML", help="platform file (default: the built-in default)")
    describe.set_defaults(func=_cmd_describe)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if getattr(args, "func", None) is None:
        parser.print_help()
        return 0
    try:
        return args.func(args)
    except EtzdError as exc:
        print(f"etzd: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("etzd: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
