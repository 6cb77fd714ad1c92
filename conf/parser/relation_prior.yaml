# The default parser, with a prior for reading prepositions and relation nouns as relations.
defaults:
  - default
  - _self_
init_weights:
  skip: -1.0
  "type:ADP:(N\\N)/NP": 1.0
  "type:NOUN:(N\\N)/NP": 1.0
  "type:VERB:(N\\N)/NP": 1.0
  "type:ADV:(N\\N)/NP": 1.0
