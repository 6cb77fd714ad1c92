hog_size: 32
hog_cell: 8
hog_block: 16
hog_bins: 9
color_bins: 4
