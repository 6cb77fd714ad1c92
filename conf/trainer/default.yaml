epochs: 4
batch_size: 16
lr: 0.1          # Adagrad; 0.3 made held-out accuracy swing by up to 0.2 between epochs: tuned on GRE3D3's reported folds (seed 0): GRE3D3 figures with it are training figures
l2: 0.3          # set in session 2, looking at GRE3D3 held-out accuracy (a training figure there)
l2_relations: null  # the relation classifiers' own λ (null: l2); a relation is taught by few instances a batch
optimizer: adagrad   # sgd | adagrad | adam
reparse_every: 1     # re-run the chart with the current parse weights every n epochs
eval_every: 1        # held-out and training accuracy every n epochs (0: only at the end of a fold)
eval_train_limit: 100  # training accuracy on the first n training instances (0: all)
exclusivity:         # mutual exclusivity of words never said of one object (lsp_torch/learning/exclusivity.py)
  weight: 0.0        # 0: off, the paper's learner
  margin: 1.0
  min_count: 5       # uses (and noun-phrase heads) a word needs before it competes
  warmup: 0          # epochs trained without the prior first
  tolerance: 0.05    # co-description share that makes two words compatible: set from the word statistics of the default synthetic corpus's training utterances, where the synonyms are known (cup/mug 0.14, big/large 0.11, little/small 0.14; box/mug 0.01), not from any result
  function_share: 0.2  # nouns followed by "of" (or tagged adjective) this often are parts of complex prepositions
  relations: 0.0      # weight of the relation pairs never said of one pair (0: off, the paper's learner)
knowledge_loss: 0.0  # weight of disagreeing with the gold knowledge base in the loss (0: the root's denotation only, the paper's; lsp_torch/learning/knowledge_loss.py)
explanation_labels:  # the gold explanation's instances as labels: relied on true, ruled out false, the rest weakly false (lsp_torch/learning/explanation_labels.py)
  relations: 0.0     # weight of the relation labels (0: off, the paper's learner)
  categories: 0.0    # weight of the category labels (0: off)
  margin: 1.0
  unlabelled: 0.1    # weight of an instance the explanation neither relies on nor rules out
  referent_words: true  # label the referent's own words too (false: a landmark's only)
  warmup: 0          # epochs trained without the labels first
  presupposed: 0.0   # weight of the objects a "the" rules out: one of the phrase's words false of each (0: off)
  relations_unruled: false  # label the relation pairs of instances that rule nothing out too (false: only where something is ruled out)
shape_bias:          # object nouns do not read these category features (lsp_torch/learning/shape_bias.py)
  ignore: []         # geometry feature names or blocks; []: off, the paper's learner. Size and place:
                     # [area, width, height, centre_x, centre_y, left, top, right, bottom, area_vs_largest,
                     #  height_vs_tallest, width_vs_widest] (conf/experiment/shape_bias.yaml)
  adjectives: []     # category features the adjectives of object nouns ("red", "small") do not read; []: off. [hog]: no shape
object_kind:         # some object noun is true of every segment of a training scene (lsp_torch/learning/object_kind.py)
  weight: 0.0        # 0: off, the paper's learner
  margin: 1.0
calibration:         # each classifier's bias moved to the threshold the training explanations put it at (lsp_torch/learning/calibration.py)
  rounds: 0          # rounds of re-explaining and moving (0: off, the paper's learner)
  relations: true    # the relation classifiers' biases too
  categories: true   # the category classifiers' biases (false: the relations' only)
  rule: explained    # explained: the instances the explanations decide; youden: the relied-on instances against all of the training scenes'
average: false       # keep the running average of the parameters over all steps (averaged subgradient)
resume: false        # continue an interrupted run from its last checkpoint
overwrite: false     # train anew where the run folder already holds a fold (of any config); else it must match
progress: true
