# Terminations (BeyondMimic's, with the paper's per-stage thresholds of Table "Three-stage curriculum"); each key
# is a function of robonaldo/task/terminations.py. The time-out (env.episode_length_s) and the simulation-instability
# check (env.max_qvel, with non-finite states) always apply.
anchor_height: {params: {threshold: "${stage.anchor_dz_termination}"}}
# The paper is silent on the anchor orientation; BeyondMimic's 0.8 is kept. The official code removes this term.
anchor_orientation: {params: {threshold: 0.8}}
end_effector_height: {params: {threshold: "${stage.eef_dz_termination}"}}
# Not in the paper: a NaN/inf state or sensor reading ends the world's episode (counted as progress.jsonl's
# terminations/nonfinite_state); the instability check resets such a world even without this row.
nonfinite_state: {}
