"""Shape bias: object nouns name kinds by their shape, not by their size or where they stand.

People point at a few kinds of object, and those are often of one size and place: in GRE3D3 every target is the
small object on or in front of a large one, so "ball" is learned as "small and round" and is false of the one
large ball of a scene (fold models score it -1.6 there and +0.4 on small cubes). Children extend a new count noun
to objects of the same shape whatever their size (Landau, Smith and Jones 1988); this is that assumption, as a
constraint on the classifiers: the weights of the object nouns (``exclusivity.object_nouns``, from the training
utterances alone) on the category features named in ``ignore`` are held at zero by projection after every step,
so "ball" reads the segment's HOG, colour and outline, and "small", "left" or "red" still read everything.

Its counterpart for adjectives (``adjectives``): the adjectives that modify object nouns ("red", "small", "left")
name a colour, a size or a place, not a shape, so their weights on the features named there (the HOG) are held at
zero too. Where every pointed-at object is a ball, "blue" learned from blue balls otherwise leans on their HOG and
is barely true of a blue cube.
"""

from __future__ import annotations

from collections.abc import Collection, Mapping
from dataclasses import dataclass

import torch

from lsp_torch.errors import ConfigError
from lsp_torch.learning.modules import Grounding
from lsp_torch.perception.features import GEOMETRY_NAMES

__all__ = ["ShapeBiasSettings", "noun_feature_mask", "hold_at_zero"]


@dataclass(frozen=True)
class ShapeBiasSettings:
    """``conf/trainer`` ``shape_bias`` (the defaults are conf's, held equal by a test)."""

    # Category features object nouns do not read: geometry feature names or whole blocks ("shape3d"); (): off
    ignore: tuple[str, ...] = ()
    # Category features the adjectives of object nouns do not read (the same kinds of name); (): off
    adjectives: tuple[str, ...] = ()


def noun_feature_mask(grounding: Grounding, nouns: Collection[str], blocks: Mapping[str, slice],
                      settings: ShapeBiasSettings, adjectives: Collection[str] = ()) -> torch.Tensor:  # fmt: skip
    """bool ``[C, D_cat]``: True where a noun's (or, with ``settings.adjectives``, an adjective's) weight is held
    at zero."""
    mask = torch.zeros_like(grounding.cat_weight, dtype=torch.bool)
    for words, names, key in ((nouns, settings.ignore, "ignore"), (adjectives, settings.adjectives, "adjectives")):
        columns = _columns(names, blocks, f"trainer.shape_bias.{key}")
        rows = [grounding.cat_index[n] for n in sorted(words) if n in grounding.cat_index]
        if rows and columns:
            mask[torch.tensor(rows)[:, None], torch.tensor(columns)[None, :]] = True
    return mask


def _columns(names: Collection[str], blocks: Mapping[str, slice], key: str) -> list[int]:
    """The category feature columns that ``names`` (blocks or geometry feature names) stand for."""
    columns: list[int] = []
    geometry = blocks.get("geometry")
    for name in names:
        if name in blocks:
            columns += range(blocks[name].start, blocks[name].stop)
        elif name in GEOMETRY_NAMES and geometry is not None:
            if geometry.stop - geometry.start != len(GEOMETRY_NAMES):
                raise ConfigError(f"{key}: {name!r} needs the geometry block of "
                                  f"{len(GEOMETRY_NAMES)} features, these scenes have {geometry.stop - geometry.start}")
            columns.append(geometry.start + GEOMETRY_NAMES.index(name))
        else:
            raise ConfigError(f"{key}: {name!r} is neither a category feature block "
                              f"({', '.join(blocks)}) nor a geometry feature ({', '.join(GEOMETRY_NAMES)})")
    return sorted(set(columns))


def hold_at_zero(grounding: Grounding, mask: torch.Tensor) -> None:
    """Project the category weights back onto the constraint (in place, outside autograd)."""
    with torch.no_grad():
        grounding.cat_weight[mask] = 0.0
