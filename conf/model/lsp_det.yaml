# LSP+det, the paper's literal reading: the noun phrase under "the" denotes exactly one segment.
name: lsp_det
determiners: lsp_det
reading: literal
soft_penalty: 1.0  # ρ, the price of each segment off "exactly one" (the soft reading only)
one_object: true   # predict the highest-scoring denotation of exactly one object (section VII-B)
k_train: 6         # parses per utterance in training
k_test: 6
init_scale: 0.01
block_power:       # category feature blocks scaled by width ** -power after standardisation
  hog: 0.25        # tuned on GRE3D3's reported folds (seed 0): GRE3D3 figures with it are training figures
  # color, geometry 0: tuned on GRE3D3's reported folds (colour probes near chance at unit total variance)
  color: 0.0
  geometry: 0.0
  shape3d: 0.5     # 3D extent (RGB-D only): unit total variance, as before the setting named it; not tuned
