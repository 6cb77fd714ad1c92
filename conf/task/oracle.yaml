name: oracle
prune: true  # drop noun phrases that denote nothing in the gold scene while parsing (pruning by meaning)
