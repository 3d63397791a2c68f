"""A Hydra sweeper that launches a given list of jobs, each with its own overrides (``robonaldo reproduce``)."""
