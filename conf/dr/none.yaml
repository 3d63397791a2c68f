# Domain randomization off.
reset: {}
interval: {}
