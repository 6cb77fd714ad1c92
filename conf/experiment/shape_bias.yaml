# @package _global_
# Shape bias (issue 16; lsp_torch/learning/shape_bias.py): object nouns ("ball", "cube", "mug") do not read the
# segment's size or place, so a noun learned from small pointed-at objects still names a large one:
#   python train.py experiment=shape_bias
# The features are the geometry block's size and position features, named by what they measure (not chosen by
# looking at any result); the outline's aspect and fill, the HOG and the colour histogram stay. The 3D extents of
# RGB-D scenes (block shape3d) are sizes too but also proportions (a book is flat); they stay.
# On or off was decided on GRE3D3's development folds inside the training folds (dev_folds=4, seeds 0-2: all
# objects 0.771 -> 0.910 on average, Table I 0.833 -> 0.893; session 21), never on the test folds; the paper's
# learner stays the default.
trainer:
  shape_bias:
    ignore: [area, width, height, centre_x, centre_y, left, top, right, bottom, area_vs_largest, height_vs_tallest,
             width_vs_widest]
