# The annotated boxes as segments (an ablation: no perception errors).
mode: oracle
match_iou: 0.5
