# Paper Table "Simulation results and ablations", "W/o stabilization": no post-kick stabilization mode; at contact
# the clock resets to locomotion at once (t_stab = 0).
name: no_stabilization
stages: [3]
removes: [stabilization]
