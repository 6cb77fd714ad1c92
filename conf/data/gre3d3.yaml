# Any corpus in the GRE3D3 layout: python evaluate.py data=gre3d3 data.root=DIR
name: gre3d3
root: ${paths.shared}/data/gre3d3
gold_lexicon: ${paths.shared}/data/gold_lexicon.json
