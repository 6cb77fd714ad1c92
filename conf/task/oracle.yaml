name: oracle
k: 10        # parses kept per description: correct when any of them denotes the target alone
prune: true  # drop noun phrases that denote nothing in the gold scene while parsing (pruning by meaning)
