# The synthetic corpus with the bias of people's corpora (issue 16): every description is of a mug (each scene
# has one or more), so "mug" is the only type word said of targets, and the other objects are named only as
# landmarks, in the relational fifth of the descriptions. The all-objects evaluation on it shows whether words
# learned from such data transfer to the objects nobody pointed at.
#   python train.py data=synthetic_biased
defaults:
  - synthetic
  - _self_

name: synthetic_biased
generator:
  target_categories: [mug]
  relational_share: 0.2
