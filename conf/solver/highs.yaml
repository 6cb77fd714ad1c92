# the same LP through highspy (vertex solutions)
name: highs
