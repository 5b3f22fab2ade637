"""Run videos: the overview and wrist cameras side by side, one frame per tick, H.264 MP4.

Frames come from the Robot protocol's `capture` (the same renders perception sees, no
ground truth), so recording never changes a run: captures draw no random numbers. Encoding
goes through imageio's ffmpeg plugin; `imageio-ffmpeg` ships the ffmpeg binary in its wheel,
so nothing is downloaded or installed system-wide.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import imageio.v2 as imageio
import numpy as np
from numpy.typing import NDArray

from skills.robot import Robot

CAMERAS = ("overview", "wrist")
BLOCK = 16  # H.264 macro block: frame sides are padded to multiples of it


def side_by_side(images: list[NDArray[np.uint8]]) -> NDArray[np.uint8]:
    """Images scaled to the tallest one's height, concatenated left to right, padded black
    to multiples of 16 pixels."""
    height = max(im.shape[0] for im in images)
    scaled = [
        im
        if im.shape[0] == height
        else cv2.resize(im, (round(im.shape[1] * height / im.shape[0]), height))
        for im in images
    ]
    row = np.concatenate(scaled, axis=1)
    h, w = row.shape[:2]
    pad_h, pad_w = -h % BLOCK, -w % BLOCK
    return np.pad(row, ((0, pad_h), (0, pad_w), (0, 0)))


class VideoRecorder:
    """Appends one side-by-side frame per call of `record`; `close` finishes the file."""

    def __init__(
        self, path: Path | str, robot: Robot, fps: float, cameras: tuple[str, ...] = CAMERAS
    ) -> None:
        missing = [c for c in cameras if c not in robot.cameras]
        if missing:
            raise ValueError(f"robot has no camera {missing}; it has {list(robot.cameras)}")
        self.path = Path(path)
        self.robot = robot
        self.cameras = cameras
        self.frames = 0
        self._writer = imageio.get_writer(
            self.path, fps=fps, codec="libx264", quality=7, macro_block_size=1
        )

    def record(self, *_: object) -> None:
        """Capture every camera now and append the frame (fits `Runner.on_tick`)."""
        frame = side_by_side([self.robot.capture(c).rgb for c in self.cameras])
        self._writer.append_data(frame)
        self.frames += 1

    def close(self) -> None:
        self._writer.close()
