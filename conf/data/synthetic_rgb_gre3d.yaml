# Hard case for RGB segmentation in GRE3D3's terms: balls and cubes only, most scenes with a ball or cube stacked
# on a cube, half of the stacks of one colour (a ball on a cube of its colour: a circle on a hexagon, no outline).
#   python evaluate.py task=perception data=synthetic_rgb_gre3d data.generator.scenes=80
defaults:
  - synthetic_rgb
  - _self_

name: synthetic_rgb_gre3d
generator:
  scene:
    categories: [ball, cube]
    max_objects: 7
    stack_share: 0.8
    same_colour_stacks: 0.5
