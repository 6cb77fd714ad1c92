"""Corpora in the project layout (descriptions.csv, scenes.json, stimuli/, stimuli_clean/) and their folds."""

from lsp_torch.data.corpus import AnnotatedObject, Corpus, CorpusError, Example, Scene, SkippedRow, load_corpus
from lsp_torch.data.folds import Fold, make_folds

__all__ = [
    "AnnotatedObject",
    "Corpus",
    "CorpusError",
    "Example",
    "Fold",
    "Scene",
    "SkippedRow",
    "load_corpus",
    "make_folds",
]
