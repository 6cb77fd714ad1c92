# The default parser with place words read as locations ("the cube on the right"), favoured by a prior.
defaults:
  - default
  - _self_
locations: true
init_weights:
  skip: -1.0
  "type:NOUN:((N\\N)\\((N\\N)/NP))\\(NP/N)": 0.5
  "type:ADJ:((N\\N)\\((N\\N)/NP))\\(NP/N)": 0.5
