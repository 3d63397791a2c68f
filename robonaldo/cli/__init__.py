"""The command line: the Typer app (``commands``), Hydra jobs and config composition, reproduce, bench and the
override allowlist. Imports every layer; the only layer that composes the config, and nothing imports it.
"""
