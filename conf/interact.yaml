# python interact.py [run_dir=RUN] [experiment=object_nouns] [data=gre3d3|synthetic] [source=corpus|images|rgbd source_root=DIR] [port=8000]
defaults:
  - paths: default
  - data: synthetic
  - segmentation: auto
  - features: default
  - parser: default
  - model: lsp_det
  - solver: lp
  - generation: default
  - trainer: default   # its word-meaning priors are online's (below); experiment=object_nouns etc. switch them on
  - _self_
  - experiment: null

seed: 0
source: corpus       # corpus: the scenes of data=...; images: a folder of images; rgbd: color/, depth/, intrinsics.json
source_root: null
run_dir: null        # a training run to start from (its fold `fold`); null: an empty model that grows as people talk
fold: 0
log_dir: ${paths.output_dir}/interactions   # interactions.jsonl, the scenes used, and the online model (model.pt)
host: 127.0.0.1
port: 8000
max_text: 300        # characters
find_margin: 1.0     # find mode asks which one when other segments come within this margin of the best (not tuned)
find_solver: highs   # find mode's inference: the same answers as lp, with no compilation per new problem shape
max_body: 16384      # bytes of a request body; larger ones get 413 before they are read
speak: true          # read descriptions aloud through espeak-ng when it is installed
generation:
  min_count: 1           # a model taught interactively starts from a handful of utterances
  min_relation_count: 2
online:
  steps: 3           # subgradient steps per example
  replay: 8          # earlier examples mixed into each step
  lr: 0.3
  l2: 0.3
  exclusivity: ${trainer.exclusivity}   # the word-meaning priors (issue 16), as the batch learner has them
  shape_bias: ${trainer.shape_bias}
  object_kind: ${trainer.object_kind}

hydra:
  output_subdir: null
  run:
    dir: ${paths.output_dir}/interact/${now:%Y-%m-%d_%H-%M-%S}
  job:
    chdir: false
