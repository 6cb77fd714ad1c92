# CCG chart parser and lexicon induction
beam: 12            # items kept per chart cell and category (set by the oracle check on GRE3D3, gold KBs only)
rules: [forward_application, backward_application]
min_tag_share: 0.2  # POS tags a word carries less often than this are treated as tagger slips (oracle check on GRE3D3)
noun_categories: [N, N/N, N\N]  # syntactic types of nouns' category entries (N/N: noun compounds, "the tennis ball")
locations: false    # nouns and adjectives also read as places ("the cube on the right": right(x), no landmark)
init_weights:       # parse-model weights before learning
  skip: -1.0
