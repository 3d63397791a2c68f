# @package _global_
# No experiment row selected.
experiment:
  row: none
  order: null
  label: null
  section: null
  regime: null
  chain: []
  alive: terminations   # experiment.alive: the stage's terminations end an episode as not alive (or: fall)
  paper: {}
