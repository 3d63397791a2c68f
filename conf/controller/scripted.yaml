# A scripted high-level controller (paper "High-level control interface": another controller drives the same
# low-level policy without retraining). Each segment moves the desired anchor by (forward, lateral) m and turns it
# by yaw rad relative to the anchor's current pose, until the episode step until_step; the kick triggers at
# trigger_step. The values are an example: walk forward 1 s, then trigger.
name: scripted
segments:
  - {until_step: 50, forward: 0.3, lateral: 0.0, yaw: 0.0}
  - {until_step: 500, forward: 0.0, lateral: 0.0, yaw: 0.0}
trigger_step: 50
