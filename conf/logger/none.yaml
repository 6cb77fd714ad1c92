enabled: false
samples: 0
images: 0
