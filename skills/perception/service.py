"""The `service` adapter: Segmenter and PoseEstimator backed by a remote perception service.

The robot side stays the same whether perception runs in-process or on a GPU host behind
`crux perception serve`; this client speaks the JSON format in `wire` over stdlib HTTP.
"""

from __future__ import annotations

import json
import os
import urllib.error
import urllib.request
from typing import Any

import numpy as np
import trimesh
from numpy.typing import NDArray

from skills.perception import wire
from skills.perception.types import Mask, PoseEstimate
from skills.robot import Pose, RGBDFrame


class PerceptionServiceError(RuntimeError):
    """The service answered with an error, or could not be reached; `status` 0 for the latter."""

    def __init__(self, status: int, message: str) -> None:
        super().__init__(f"perception service: {message}" + (f" (HTTP {status})" if status else ""))
        self.status = status
        self.message = message


class PerceptionClient:
    """Implements both Segmenter and PoseEstimator against a service at `url`; `token` (by
    default $CRUX_PERCEPTION_TOKEN, kept out of task specs) is sent as a bearer token."""

    def __init__(self, url: str, timeout: float = 30.0, token: str | None = None) -> None:
        self.url = url.rstrip("/")
        self.timeout = timeout
        self.token = token if token is not None else os.environ.get(wire.TOKEN_ENV) or None

    def _call(self, path: str, body: dict[str, Any] | None = None) -> dict[str, Any]:
        data = None if body is None else json.dumps(body).encode()
        headers = {"Content-Type": "application/json"}
        if self.token:
            headers["Authorization"] = f"Bearer {self.token}"
        request = urllib.request.Request(
            self.url + path, data=data, method="GET" if body is None else "POST", headers=headers
        )
        try:
            with urllib.request.urlopen(request, timeout=self.timeout) as response:
                return json.loads(response.read())
        except urllib.error.HTTPError as e:
            try:
                message = json.loads(e.read()).get("error", e.reason)
            except (json.JSONDecodeError, AttributeError):
                message = str(e.reason)
            raise PerceptionServiceError(e.code, message) from e
        except (urllib.error.URLError, OSError) as e:
            raise PerceptionServiceError(0, f"cannot reach {self.url}: {e}") from e

    def health(self) -> dict[str, Any]:
        return self._call("/health")

    def segment(self, rgb: NDArray[np.uint8], prompt: str) -> list[Mask]:
        reply = self._call("/segment", {"rgb": wire.encode_png(rgb), "prompt": prompt})
        return [wire.mask_from_json(m, f"masks[{i}]") for i, m in enumerate(reply["masks"])]

    def estimate(
        self, frame: RGBDFrame, mask: Mask, mesh: trimesh.Trimesh, prior: Pose | None = None
    ) -> PoseEstimate:
        body = {
            "frame": wire.frame_to_json(frame),
            "mask": wire.mask_to_json(mask),
            "mesh": wire.mesh_to_json(mesh),
            "prior": None if prior is None else wire.pose_to_json(prior),
        }
        return wire.estimate_from_json(self._call("/estimate", body))
