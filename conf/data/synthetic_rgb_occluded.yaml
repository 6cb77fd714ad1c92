# Hard case for RGB segmentation: objects partly hidden by the objects in front of them. The camera is lower
# (eye 0.3 m above the table instead of 0.52 m), scenes hold 5-8 objects, and an object stays on the table
# when 30% of it is seen (instead of 35%).
#   python evaluate.py task=perception data=synthetic_rgb_occluded data.generator.scenes=80
defaults:
  - synthetic_rgb
  - _self_

name: synthetic_rgb_occluded
generator:
  min_visible_share: 0.3
  scene:
    min_objects: 5
    max_objects: 8
  render:
    eye: [0.0, 0.3, -0.35]
