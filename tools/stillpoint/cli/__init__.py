"""Thin argparse front ends; each subcommand module has `add_parser()` and a typed `main()`."""
