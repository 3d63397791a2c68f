"""The RoboNaldo task as an rsl-rl VecEnv: the environment, its term functions (observations, rewards, terminations,
events) and their managers, the soccer state, the Stage-3 modes and planner, AMP's Phi, and what is built. Imports
core, sim and motion; the terms know the task by ``context.TaskContext``.
"""
