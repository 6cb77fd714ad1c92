# The synthetic corpus without depth: colour images only, so scenes are segmented by the RGB segmenter, as
# GRE3D3's and Stars2's pictures are. The hard cases for it build on this one (synthetic_rgb_stacks,
# synthetic_rgb_grey, synthetic_rgb_occluded):
#   python evaluate.py task=perception data=synthetic_rgb data.generator.scenes=80
defaults:
  - synthetic
  - _self_

name: synthetic_rgb
generator:
  render:
    depth: false
