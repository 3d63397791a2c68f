# @package _global_
# No experiment row selected.
experiment:
  row: none
  order: null
  label: null
  section: null
  regime: null
  chain: []
  paper: {}
