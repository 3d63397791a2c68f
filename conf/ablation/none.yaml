# No ablation: the full method.
name: none
