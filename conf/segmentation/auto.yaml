# Segmentation from pixels (region growing over colour, convex merging), never looking at the annotation.
mode: auto
match_iou: 0.5
params:
  saturation: 0.3
  value: 0.12
  color_step: 18.0
  min_region: 100
  hue_degrees: 30.0
  cover: 0.97
  gap: 3
  min_area: 150
  max_aspect: 10.0
