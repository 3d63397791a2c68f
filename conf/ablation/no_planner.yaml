# Paper Table "Simulation results and ablations", "Stage 2->3 w/o planner": Stage 3 without the planner interface,
# i.e. Stage 2 continued under Stage 3's moving-ball randomization and weights. No locomotion command, trigger or
# modes: the reference anchor stays the observed cue, the clock runs as in Stage 2, and the locomotion terms
# (reward.loco, which track the command) are off. Proximity relaxation stays (it does not need the planner).
name: no_planner
stages: [3]
removes: [planner]
