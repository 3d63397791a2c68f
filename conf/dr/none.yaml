# Domain randomization off.
enabled: false
