# python evaluate.py task=perception|oracle data=gre3d3 report_path=F
defaults:
  - paths: default
  - data: gre3d3
  - segmentation: auto
  - features: default
  - parser: default
  - task: perception
  - _self_

seed: 0
report_path: null  # JSON report; relative paths are taken from where the command was started

hydra:
  run:
    dir: ${paths.output_dir}/evaluate/${task.name}/${now:%Y-%m-%d_%H-%M-%S}
  job:
    chdir: false
