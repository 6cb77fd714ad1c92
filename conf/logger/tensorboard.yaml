enabled: true
samples: 5   # training utterances whose best parse is written as text each epoch
images: 4    # held-out scenes drawn with their predicted denotation at the end of each fold
