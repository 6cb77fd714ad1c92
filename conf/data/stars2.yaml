# Stars2's flat pictures (../shared/data/stars2, read its README): ~15 grey cubes, balls and cones on white, one
# red object a picture; relations are needed in half the conditions. Its own gold lexicon (cone, grey, "on the
# right side of") is for judging and oracle checks only.
name: stars2
root: ${paths.shared}/data/stars2
gold_lexicon: ${paths.shared}/data/stars2/gold_lexicon.json
