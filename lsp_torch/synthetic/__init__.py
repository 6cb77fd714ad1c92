"""A seeded generator of RGB-D tabletop corpora in the project's corpus layout."""
