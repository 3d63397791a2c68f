"""The simulated world: the MuJoCo scene (robot, ball, goal), the physics backends behind one interface (the C engine
batched over worlds, MuJoCo Warp) and the offscreen renderer. Imports core.
"""
