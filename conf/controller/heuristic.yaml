# The paper's heuristic planner (appendix "Heuristic planner") drives the Stage-3 interface; its numbers are
# stage.planner's (conf/stage/3.yaml).
name: heuristic
