# The default parser with place words read as locations ("the cube on the right": right(x), no landmark;
# lsp_torch/semantics/lexicon.py), and a +0.5 prior on those entries. Not chosen (session 31, GRE3D3's one-split
# development folds dev_folds=4, experiment=relation_thresholds, seeds 0 / 1: Table III 1.000 / 0.700 against
# 0.948 / 0.900); L2 shrinks the prior to ~0.01 by the last epoch and the learned parser never picks the reading.
#   python evaluate.py task=oracle data=gre3d3 parser=locations
defaults:
  - default
  - _self_
locations: true
init_weights:
  skip: -1.0
  "type:NOUN:((N\\N)\\((N\\N)/NP))\\(NP/N)": 0.5
  "type:ADJ:((N\\N)\\((N\\N)/NP))\\(NP/N)": 0.5
