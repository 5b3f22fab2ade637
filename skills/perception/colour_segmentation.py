"""Colour-prompt segmentation: a weight-free Segmenter (HSV threshold + connected components).

Task objects in the cell are saturated plastic on a grey or wooden table, so hue and
saturation separate them: masks reach IoU 0.97-0.99 against MuJoCo's segmentation
render. A prompt names a colour ("red lego brick") or gives one explicitly: `rgb(200, 30, 30)`
(or 0-1 floats as in MJCF, `rgb(0.8, 0.1, 0.1)`), `#c81e1e`, or `hsv(h0-h1, s0-s1, v0-v1)` in
OpenCV units (H 0-179, S and V 0-255; h0 > h1 wraps round red).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import cast

import cv2
import numpy as np
from numpy.typing import NDArray

from skills.perception.types import Mask

# Hue bands in OpenCV units (degrees / 2); (lo, hi) with lo > hi wrapping through 0.
NAMED_HUES: dict[str, tuple[int, int]] = {
    "red": (172, 7),
    "orange": (8, 19),
    "yellow": (20, 34),
    "green": (35, 85),
    "cyan": (86, 99),
    "blue": (100, 128),
    "purple": (129, 150),
    "violet": (129, 150),
    "magenta": (151, 171),
    "pink": (151, 171),
}
UNSEPARABLE = ("white", "black", "grey", "gray", "silver")

_HSV_RE = re.compile(
    r"hsv\(\s*(\d+)\s*-\s*(\d+)\s*,\s*(\d+)\s*-\s*(\d+)\s*,\s*(\d+)\s*-\s*(\d+)\s*\)"
)
_NUM = r"\s*(\d+(?:\.\d*)?)\s*"
_RGB_RE = re.compile(rf"rgb\({_NUM},{_NUM},{_NUM}\)")
_HEX_RE = re.compile(r"#([0-9a-f]{6})\b")


@dataclass(frozen=True)
class ColourRange:
    """An HSV box in OpenCV units; `hue[0] > hue[1]` wraps through 0 (red)."""

    hue: tuple[int, int]
    sat: tuple[int, int] = (130, 255)  # plastics are saturated; wood and grey are not
    val: tuple[int, int] = (20, 255)

    def __post_init__(self) -> None:
        for name, (lo, hi), top in (("hue", self.hue, 179), ("sat", self.sat, 255)):
            if not (0 <= lo <= top and 0 <= hi <= top):
                raise ValueError(f"{name} range {lo}-{hi} is outside 0-{top}")
        lo, hi = self.val
        if not (0 <= lo <= hi <= 255) or self.sat[0] > self.sat[1]:
            raise ValueError(f"sat/val ranges must be lo <= hi in 0-255: {self.sat} {self.val}")

    def threshold(self, hsv: NDArray[np.uint8]) -> NDArray[np.uint8]:
        """255 where a pixel lies in the box, else 0."""
        (h0, h1), (s0, s1), (v0, v1) = self.hue, self.sat, self.val
        if h0 <= h1:
            out = cv2.inRange(hsv, (h0, s0, v0), (h1, s1, v1))
        else:
            low = cv2.inRange(hsv, (0, s0, v0), (h1, s1, v1))
            high = cv2.inRange(hsv, (h0, s0, v0), (179, s1, v1))
            out = cv2.bitwise_or(low, high)
        return cast(NDArray[np.uint8], out)  # cv2's stubs drop the dtype


def _range_around_rgb(r: int, g: int, b: int) -> ColourRange:
    """A hue band of +-8 units around the colour, saturation and value well below its own."""
    if max(r, g, b) > 255:
        raise ValueError(f"rgb({r}, {g}, {b}) has a channel above 255")
    pixel = np.array([[[r, g, b]]], np.uint8)
    h, s, v = (int(c) for c in cv2.cvtColor(pixel, cv2.COLOR_RGB2HSV)[0, 0])
    if s < 60:
        raise ValueError(f"rgb({r}, {g}, {b}) is too grey to separate by hue")
    return ColourRange(
        hue=((h - 8) % 180, (h + 8) % 180), sat=(int(s * 0.6), 255), val=(int(v * 0.2), 255)
    )


def parse_colour(prompt: str) -> ColourRange:
    """The colour range a prompt asks for; ValueError saying why when it names none."""
    text = prompt.lower()
    if m := _HSV_RE.search(text):
        h0, h1, s0, s1, v0, v1 = (int(x) for x in m.groups())
        return ColourRange(hue=(h0, h1), sat=(s0, s1), val=(v0, v1))
    if m := _RGB_RE.search(text):
        values = [float(x) for x in m.groups()]
        if any("." in x for x in m.groups()):  # MJCF-style 0-1 floats
            if max(values) > 1.0:
                raise ValueError(f"rgb{m.group(0)[3:]}: fractional channels must lie in 0-1")
            values = [v * 255 for v in values]
        return _range_around_rgb(*(round(v) for v in values))
    if m := _HEX_RE.search(text):
        hx = m.group(1)
        return _range_around_rgb(int(hx[0:2], 16), int(hx[2:4], 16), int(hx[4:6], 16))
    words = re.findall(r"[a-z]+", text)
    for word in words:
        if word in NAMED_HUES:
            return ColourRange(hue=NAMED_HUES[word])
    for word in words:
        if word in UNSEPARABLE:
            raise ValueError(
                f"colour {word!r} in {prompt!r} cannot be separated by hue; "
                "give an explicit hsv(h0-h1, s0-s1, v0-v1) range"
            )
    raise ValueError(
        f"no colour in prompt {prompt!r}: name one of {sorted(NAMED_HUES)} "
        "or give rgb(r, g, b), #rrggbb or hsv(h0-h1, s0-s1, v0-v1)"
    )


EDGE_MARGIN = 3  # OpenCV hue units (6 deg) a part's colour should keep from its band's edges


def _in_band(hue: int, band: tuple[int, int]) -> bool:
    lo, hi = band
    return lo <= hue <= hi if lo <= hi else (hue >= lo or hue <= hi)


def bands_text() -> str:
    """The named bands as one line, names that share a band together: 'red 172-7, ...'."""
    names: dict[tuple[int, int], list[str]] = {}
    for name, band in NAMED_HUES.items():
        names.setdefault(band, []).append(name)
    return ", ".join(f"{'/'.join(n)} {lo}-{hi}" for (lo, hi), n in names.items())


def band_name(hue: int) -> str:
    """The named band a hue falls in (the first name of a shared band: purple, magenta)."""
    return next(name for name, band in NAMED_HUES.items() if _in_band(hue, band))


def colour_problem(prompt: str, rgb: tuple[float, float, float]) -> str | None:
    """Why the classical adapter would not find a part of colour `rgb` (0-1 channels, as in
    MJCF) asked for with `prompt`, or None. The part's own hue must lie inside the prompt's
    band, `EDGE_MARGIN` away from its edges (lighting and shading move the rendered hue by a
    few units), and be saturated and bright enough: an orange at hue 20 is 'yellow', and
    "orange peg" then finds nothing at run time."""
    try:
        band = parse_colour(prompt)
    except ValueError as err:
        return str(err)
    pixel = np.array([[[round(c * 255) for c in rgb]]], np.uint8)
    h, s, v = (int(c) for c in cv2.cvtColor(pixel, cv2.COLOR_RGB2HSV)[0, 0])
    lo, hi = band.hue
    inner = f"{(lo + EDGE_MARGIN) % 180}-{(hi - EDGE_MARGIN) % 180}"
    if s < band.sat[0]:
        return (
            f"has saturation {s} (OpenCV, 0-255), below the prompt's {band.sat[0]}: the "
            "adapter cannot tell it from the table; use a more saturated colour"
        )
    if v < band.val[0]:
        return f"has value {v} (OpenCV, 0-255), below the prompt's {band.val[0]}: too dark"
    if not _in_band(h, band.hue):
        called = band_name(h)
        a, b = NAMED_HUES[called]
        return (
            f"is OpenCV hue {h}, which the classical adapter calls {called!r} ({a}-{b}), "
            f"outside the prompt's band {lo}-{hi}: give the part a hue of {inner} or name "
            f"{called!r} in the prompt"
        )
    edge = min((h - lo) % 180, (hi - h) % 180)
    if edge < EDGE_MARGIN:
        return (
            f"is OpenCV hue {h}, {edge} from the edge of the prompt's band {lo}-{hi}: the "
            f"rendered hue varies by a few units and detection may fail; use a hue of {inner}"
        )
    return None


class ColourSegmenter:
    """Segmenter: threshold the prompt's colour, fill holes (highlights), keep large blobs."""

    def __init__(self, min_area: int = 60, max_instances: int = 8) -> None:
        self.min_area = min_area
        self.max_instances = max_instances

    def segment(self, rgb: NDArray[np.uint8], prompt: str) -> list[Mask]:
        """Instances of the prompted colour, largest first; score = area / largest area."""
        rgb = np.ascontiguousarray(rgb)
        if rgb.ndim != 3 or rgb.shape[2] != 3 or rgb.dtype != np.uint8:
            raise ValueError(f"rgb must be uint8 (H, W, 3), got {rgb.dtype} {rgb.shape}")
        hsv = cast(NDArray[np.uint8], cv2.cvtColor(rgb, cv2.COLOR_RGB2HSV))
        binary = parse_colour(prompt).threshold(hsv)
        kernel = np.ones((3, 3), np.uint8)  # square: keeps the corners of boxy parts
        binary = cast(NDArray[np.uint8], cv2.morphologyEx(binary, cv2.MORPH_OPEN, kernel))
        # Specular highlights are unsaturated: fill each blob's holes from its outer contour.
        contours, _ = cv2.findContours(binary, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
        filled = np.zeros_like(binary)
        cv2.drawContours(filled, contours, -1, 255, thickness=cv2.FILLED)
        n, labels, stats, _ = cv2.connectedComponentsWithStats(filled, connectivity=8)
        areas = stats[1:, cv2.CC_STAT_AREA]
        order = [i + 1 for i in np.argsort(-areas) if areas[i] >= self.min_area]
        order = order[: self.max_instances]
        if not order:
            return []
        largest = float(stats[order[0], cv2.CC_STAT_AREA])
        masks = []
        for idx in order:
            x, y, w, h, area = stats[idx]
            masks.append(
                Mask(
                    mask=labels == idx,
                    score=float(area) / largest,
                    bbox=(int(x), int(y), int(x + w), int(y + h)),
                    label=prompt,
                )
            )
        return masks
