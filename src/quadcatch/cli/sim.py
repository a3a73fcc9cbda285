"""``quadcatch sim …`` — simulation commands. Each ``quadcatch/cli/sim_<name>.py`` module defines
``add_parser(sim_subparsers)`` and so adds ``quadcatch sim <name>``."""

from __future__ import annotations

import argparse
import importlib
import pkgutil

import quadcatch.cli as cli_pkg


def register(sub: argparse._SubParsersAction) -> None:
    parser = sub.add_parser("sim", help="simulated robot and world (hold, throw)")
    simsub = parser.add_subparsers(dest="sim_command", metavar="SIM_COMMAND")
    simsub.required = True
    for info in sorted(pkgutil.iter_modules(cli_pkg.__path__), key=lambda m: m.name):
        if info.name.startswith("sim_"):
            importlib.import_module(f"quadcatch.cli.{info.name}").add_parser(simsub)
