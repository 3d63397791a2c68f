# No ablation: the full method.
name: none
stages: [1, 2, 3]
removes: []
