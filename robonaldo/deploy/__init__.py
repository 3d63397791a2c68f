"""Deployment: ONNX export, the deploy loop (perception, Kalman filter, FSM), sim-to-sim trials and play (rendered
episodes). Imports everything below but the CLI.
"""
