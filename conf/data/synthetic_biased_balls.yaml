# The held-out corpus's bias in GRE3D3's terms (issue 16): seven balls and cubes a scene, every description of a
# ball, cubes named only as landmarks in the relational fifth of the descriptions. Its all-objects figure shows
# whether "cube" is learned from landmark phrases alone (the held-out corpus: "cube" probe AUC 0.64):
#   python evaluate.py task=denotation data=synthetic_biased_balls 'task.variants=[lsp_det]' seed=0
defaults:
  - synthetic_biased
  - _self_

name: synthetic_biased_balls
generator:
  target_categories: [ball]
  scene:
    categories: [ball, cube]
    min_objects: 7
    max_objects: 7
