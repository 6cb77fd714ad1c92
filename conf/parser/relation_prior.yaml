# The default parser, with a prior for reading prepositions and relation nouns as relations.
defaults:
  - default
  - _self_
init_weights:
  skip: -1.0
  "type:ADP:(N\\N)/N": 1.0
  "type:NOUN:(N\\N)/N": 1.0
  "type:VERB:(N\\N)/N": 1.0
  "type:ADV:(N\\N)/N": 1.0
