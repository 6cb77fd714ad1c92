# python ground.py run_dir=RUN scene=S text="the red cube next to the small ball"
# python ground.py run_dir=RUN image=FILE text="..." [depth=DEPTH.png intrinsics="{fx:..,fy:..,cx:..,cy:..}"]
defaults:
  - _self_
  - paths: default

run_dir: ???     # a training run: fold*/model.pt (python train.py run_dir=RUN)
text: ???
scene: null      # a scene of the run's corpus, grounded by the fold model that held it out
image: null      # or any picture, grounded by the model of fold=
depth: null      # RGB-D: the depth image (16-bit PNG, millimetres) and the camera
intrinsics: null
fold: null       # the fold model to use (default: the one that held the scene out; 0 for pictures)
out: null        # a PNG with the boxes drawn: chosen (green), landmarks (blue), others (grey)
json: null       # the grounding as JSON
solver: highs    # the same answers as lp (tested), with no compilation per new problem shape
margin: 1.0      # below this margin to the second-best segment the answer counts as unsure (not tuned)

hydra:
  output_subdir: null
  run:
    dir: ${paths.output_dir}/ground/${now:%Y-%m-%d_%H-%M-%S}  # its log only
  job:
    chdir: false
