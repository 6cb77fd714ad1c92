"""From pixels to segments and feature tensors; knows no words."""
