# Hard case for RGB segmentation: grey and white objects on a white table (no saturated colour to find them
# by; Stars2's grey shapes on a white page, in 3D).
#   python evaluate.py task=perception data=synthetic_rgb_grey data.generator.scenes=80
defaults:
  - synthetic_rgb
  - _self_

name: synthetic_rgb_grey
generator:
  scene:
    colors: [grey, white]
  render:
    table_albedo: [0.85, 0.85, 0.85]
