# Hard case for RGB segmentation: a stacked object in every scene that has a support, of its support's colour
# (a mug on a box of its colour: only shading and the outline part them).
#   python evaluate.py task=perception data=synthetic_rgb_stacks data.generator.scenes=80
defaults:
  - synthetic_rgb
  - _self_

name: synthetic_rgb_stacks
generator:
  scene:
    stack_share: 1.0
    same_colour_stacks: 1.0
