"""Training: rsl-rl's runner with RoboNaldo's checkpoints and progress log, and AMP on rsl-rl's PPO. Imports core, task
and lineage.
"""
