# Paper Table "Simulation results and ablations", "W/o adaptive sampling": the Stage-3 kick entry is drawn
# uniformly over tau_kick +- window instead of by failure-adaptive sampling.
name: no_adaptive_sampling
stages: [3]
removes: [adaptive_sampling]
