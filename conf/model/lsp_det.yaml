# LSP+det, the paper's literal reading: the noun phrase under "the" denotes exactly one segment.
name: lsp_det
determiners: lsp_det
reading: literal
one_object: true   # predict the highest-scoring denotation of exactly one object (section VII-B)
k_train: 6         # parses per utterance in training
k_test: 6
init_scale: 0.01
block_power:       # category feature blocks scaled by width ** -power after standardisation
  hog: 0.25
  color: 0.0
  geometry: 0.0
