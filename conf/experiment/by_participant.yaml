# @package _global_
# Held-out people, as the seed paper split (on GRE3D3 a scene-memorising baseline scores 1.0 this way)
split: participant
