"""Colour-prompt segmentation: prompt parsing, and masks on real MuJoCo renders."""

from __future__ import annotations

import numpy as np
import perception_scene as ps
import pytest

from skills.perception.colour_segmentation import ColourRange, ColourSegmenter, parse_colour
from skills.perception.silhouette import iou
from skills.perception.types import Segmenter


@pytest.fixture(scope="module")
def scene() -> ps.FineViewScene:
    return ps.FineViewScene(ps.brick(), ps.peg())


def test_named_colours_and_explicit_specs_parse() -> None:
    assert parse_colour("red lego brick").hue == (172, 7)  # wraps through 0
    assert parse_colour("the Blue peg").hue == (100, 128)
    assert parse_colour("brick hsv(10-20, 50-255, 30-200)") == ColourRange(
        (10, 20), (50, 255), (30, 200)
    )
    # Pure green is hue 60 in OpenCV units; the band is +-8 around it, whichever syntax.
    assert parse_colour("rgb(0, 255, 0)").hue == (52, 68)
    assert parse_colour("#00ff00 part").hue == (52, 68)
    assert parse_colour("rgb(0.0, 1.0, 0.0)").hue == (52, 68)  # MJCF-style 0-1 floats
    # Pure red sits at hue 0: its band must wrap.
    assert parse_colour("rgb(255,0,0)").hue == (172, 8)


@pytest.mark.parametrize(
    ("prompt", "needle"),
    [
        ("grey bracket", "cannot be separated by hue"),
        ("a brick", "no colour in prompt"),
        ("rgb(120, 120, 125)", "too grey"),
        ("rgb(1.5, 0.2, 0.2)", "must lie in 0-1"),
        ("hsv(10-200, 0-255, 0-255)", "outside 0-179"),
    ],
)
def test_prompts_without_a_usable_colour_say_why(prompt: str, needle: str) -> None:
    with pytest.raises(ValueError, match=needle):
        parse_colour(prompt)


def test_segmenter_is_a_segmenter() -> None:
    assert isinstance(ColourSegmenter(), Segmenter)


@pytest.mark.parametrize("seed", [3, 11, 27])
def test_masks_match_mujoco_segmentation(scene: ps.FineViewScene, seed: int) -> None:
    """Development renders measured IoU 0.97-0.99 against the segmentation render; allow 0.95."""
    view = scene.random_view(seed)
    seg = ColourSegmenter()
    brick = seg.segment(view.frame.rgb, "red lego brick")
    assert len(brick) >= 1
    assert iou(brick[0].mask, view.truth_mask) > 0.95
    x0, y0, x1, y1 = brick[0].bbox
    ys, xs = np.nonzero(brick[0].mask)
    assert (x0, y0, x1, y1) == (xs.min(), ys.min(), xs.max() + 1, ys.max() + 1)
    if view.distractor_mask.sum() > 500:  # the peg is in view
        peg = seg.segment(view.frame.rgb, "blue peg")
        assert iou(peg[0].mask, view.distractor_mask) > 0.9
        assert not (peg[0].mask & view.truth_mask).any()
    assert seg.segment(view.frame.rgb, "green part") == []


def test_instances_come_largest_first_with_relative_scores() -> None:
    rgb = np.full((120, 160, 3), 128, np.uint8)
    rgb[10:30, 10:30] = (200, 20, 20)  # 400 px
    rgb[50:100, 60:140] = (210, 30, 25)  # 4000 px
    rgb[105:110, 5:9] = (200, 20, 20)  # 20 px: below min_area, dropped
    masks = ColourSegmenter(min_area=60).segment(rgb, "red")
    assert [m.area for m in masks] == [4000, 400]
    assert masks[0].score == 1.0 and masks[1].score == pytest.approx(0.1)
    assert masks[0].bbox == (60, 50, 140, 100)


def test_specular_holes_are_filled() -> None:
    """A white highlight inside a red part is part of the part."""
    rgb = np.full((80, 80, 3), 128, np.uint8)
    rgb[20:60, 20:60] = (200, 20, 20)
    rgb[35:42, 35:42] = (255, 250, 250)
    (mask,) = ColourSegmenter().segment(rgb, "red")
    assert mask.area == 40 * 40
