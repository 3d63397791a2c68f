"""Deprecated: ``compose_config`` moved to ``robonaldo.compose`` and the Hydra job functions to
``robonaldo.hydra_jobs``. Kept only for ``tests/test_env.py`` (another engineer's file) until it imports
``robonaldo.compose``; remove then."""

from robonaldo.compose import compose_config  # noqa: F401
