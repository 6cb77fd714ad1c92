# The project's own RGB-D tabletop corpus, generated on first use under ${paths.cache_dir}/synthetic/<hash of
# the settings> and reused after that. Scale it and vary it from the command line, e.g.
#   python train.py data=synthetic data.generator.scenes=1000 data.generator.seed=1
#   python train.py data=synthetic data.generator.speakers.verbose=0 data.generator.relational_share=0.6
# or write it anywhere with: python -m lsp_torch.synthetic --out DIR --scenes 1000
name: synthetic
root: null          # null: the generated corpus; a folder: a corpus written before (the generator is then ignored)
gold_lexicon: null  # null: the gold_lexicon.json the generator writes beside the corpus
generator:
  scenes: 200
  seed: 0
  descriptions_per_scene: 3
  speakers: {terse: 1.0, verbose: 1.0, relational: 1.0}   # speaker mix (relative shares of utterances)
  relational_share: 0.35   # chance of relational language, scaled by each speaker's propensity
  asr_error: 0.04          # chance of a speech-recognition error (a word dropped or substituted) per utterance
  min_visible: 250
  min_visible_share: 0.35
  target_categories: []    # the categories people describe ([]: any object; see data=synthetic_biased)
  workers: 2               # processes that render (not part of the corpus' identity)
  scene:
    categories: [mug, book, bowl, can, box, bottle]
    colors: [red, green, blue, yellow, orange, purple]   # also known: grey, white
    sizes: {small: 0.68, large: 1.0}
    min_objects: 3
    max_objects: 6
    stack_share: 0.35
    same_colour_stacks: 0.0   # chance a stacked object takes its support's colour (a hard case for segmentation)
    clutter_share: 0.3
    area_x: [-0.27, 0.27]
    area_z: [0.06, 0.62]
    gap: 0.025
    next_to: 0.09
  render:
    width: 320
    height: 240
    focal: 290.0
    eye: [0.0, 0.52, -0.3]
    look_at: [0.0, 0.0, 0.36]
    rgb_noise: 3.0
    depth_noise: 0.0012
    ambient: 0.38
    table_albedo: [0.62, 0.56, 0.47]   # linear RGB of the table top (data=synthetic_rgb_grey: a white table)
    depth: true        # false: an RGB-only corpus (no depth/), segmented from colour alone
  tracks:
    frames: 40
    dwell: [20, 30]
    short_dwell: [4, 12]
    no_dwell_share: 0.05
    joint_noise: 0.002
    aim_drift: 0.002
    user_z: [1.15, 1.3]
    shoulder_height: 0.62
