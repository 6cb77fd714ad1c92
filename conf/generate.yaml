# python generate.py run_dir=RUN scene=S target=T       (T: an annotation id such as o1, or a segment index)
# python generate.py run_dir=RUN image=FILE x=X y=Y     (the segment at pixel (X, Y) of any image)
defaults:
  - _self_
  - paths: default
  - generation: default

run_dir: ???   # a training run: fold*/model.pt (python train.py run_dir=RUN)
scene: null
target: null
image: null
x: null
y: null
fold: 0        # the fold model used for images outside the corpus

hydra:
  output_subdir: null
  run:
    dir: ${paths.output_dir}/generate/${now:%Y-%m-%d_%H-%M-%S}  # its log only
  job:
    chdir: false
