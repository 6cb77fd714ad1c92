"""Checks against the annotation: segmentation quality, the oracle language checks, reports."""
