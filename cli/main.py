"""Entry point of the ``maggen`` command.

Each verb lives in its own module ``cli/cmd_<verb>.py`` exposing ``register(subparsers)``, which
adds its parser and sets ``func`` (a callable ``args -> int``). Benchmarks live in
``cli/bench_<name>.py`` with the same ``register`` contract, under ``maggen bench <name>``.
Modules are discovered, so adding a verb touches no shared file.
"""
from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys

from maggen import __version__
from maggen.errors import MaggenError

from . import __path__ as _cli_path

# Verbs in the order the help lists them; discovered verbs not named here come after.
_ORDER = ["scene", "field", "fieldmap", "motions", "place", "generate", "inspect", "validate",
          "train", "eval", "bench", "demo"]


def _modules(prefix: str) -> list[str]:
    names = [m.name[len(prefix):] for m in pkgutil.iter_modules(_cli_path) if m.name.startswith(prefix)]
    return sorted(names, key=lambda n: (_ORDER.index(n) if n in _ORDER else len(_ORDER), n))


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="maggen",
        description="Synthetic body-worn IMU datasets under magnetic disturbances, and a yaw-error corrector.",
    )
    parser.add_argument("--version", action="version", version=f"maggen {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in _modules("cmd_"):
        importlib.import_module(f"maggen_cli.cmd_{name}").register(sub)
    bench = sub.add_parser("bench", help="performance and accuracy side by side with peers")
    bsub = bench.add_subparsers(dest="bench", metavar="BENCH")
    for name in _modules("bench_"):
        importlib.import_module(f"maggen_cli.bench_{name}").register(bsub)
    bench.set_defaults(func=lambda a: (bench.print_help(), 2)[1])
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        rc = args.func(args)
        sys.stdout.flush()  # a closed pipe shows here, inside the handler below
    except MaggenError as e:
        print(f"maggen {args.command}: error: {e}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"maggen {args.command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # output piped into `head` and the like: stop quietly
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141
    return int(rc or 0)


if __name__ == "__main__":
    sys.exit(main())
