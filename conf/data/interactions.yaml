# The log of interact.py as a corpus: python train.py data=interactions data.root=LOG_DIR
# (scenes are the ones people used, objects their segments, targets the segments they pointed at)
name: interactions
format: interactions
root: ???
gold_lexicon: null
