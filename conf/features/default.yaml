hog_size: 32
hog_cell: 8
hog_block: 16
hog_bins: 9
color_bins: 4
mask_relations: false  # add mask contact terms (resting on, touching) to the relation features
mask_contact_px: 3
proximity_relations: false  # add box proximity terms (the gap in box sizes, nearest segment) to the relation features
