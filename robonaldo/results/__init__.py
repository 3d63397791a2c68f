"""Evaluation and the report: the paper's metrics, held-out episodes, Table 1 and the appendix tables, each Table-1
row's status. Imports core, task, lineage and learn; the report itself imports neither torch nor the evaluator.
"""
