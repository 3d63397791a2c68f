# @package _global_
# No experiment row selected.
experiment:
  row: none
