"""The `jaxhaul` command line: one module per command (arguments, tables, printing, exit
codes), `main` parsing and delegating, `report` the output every command shares. The library
never imports this package; each command calls the library (`jaxhaul._config` for its TOML)."""

from .main import build_parser as build_parser, main as main
