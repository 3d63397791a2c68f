"""Runs and what they are: the run store (checkpoints, lineage chains, resume), the Table-1 row registry and the
shipped models. Imports core and motion.
"""
