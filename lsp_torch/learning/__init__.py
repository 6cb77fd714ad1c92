"""Learning: perceptual classifiers and the parse scorer as torch modules, trained by the weakly supervised
max-margin objective of section III-D (a latent structured SVM / M³N) with stochastic subgradients."""
