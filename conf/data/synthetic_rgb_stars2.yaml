# Hard case for RGB segmentation in Stars2's terms, in 3D: grey and white balls, cubes and cones on a white table,
# 5-8 a scene, none stacked (shading is all that parts a grey cube from a white one beside it).
#   python evaluate.py task=perception data=synthetic_rgb_stars2 data.generator.scenes=80
defaults:
  - synthetic_rgb
  - _self_

name: synthetic_rgb_stars2
generator:
  scene:
    categories: [ball, cube, cone]
    colors: [grey, white]
    min_objects: 5
    max_objects: 8
    stack_share: 0.0
    clutter_share: 0.0
  render:
    table_albedo: [0.85, 0.85, 0.85]
