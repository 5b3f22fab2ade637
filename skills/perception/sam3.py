"""The `sam3` segmenter: SAM3 (Hugging Face transformers >= 5) from a local model folder.

Language-prompted instance segmentation ("red lego brick"). Weights are never downloaded:
the folder must hold what `save_pretrained` writes for `Sam3Model` (config.json,
model.safetensors) and for its tokenizer. Install with `pip install 'crux[sam3]'`.

Why the pre- and post-processing are written here rather than taken from `Sam3Processor`:
transformers' SAM3 image processor imports torchvision, and no CPU torchvision build
matches the CPU torch this project pins. The two steps are the processor's own, minus
the box-prompt path: resize to the model's image size, scale to [0, 1], normalise with
mean = std = 0.5; then score = sigmoid(class logit) x sigmoid(presence logit), masks
upsampled bilinearly to the image and thresholded (transformers'
`post_process_instance_segmentation`, which applies no NMS either).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from skills.perception.types import Mask

INSTALL_HINT = "pip install 'crux[sam3]' (transformers >= 5)"


class Sam3Segmenter:
    """`Segmenter` backed by a SAM3 model in `model_dir` (local files only)."""

    def __init__(
        self, model_dir: Path | str, threshold: float = 0.5, mask_threshold: float = 0.5
    ) -> None:
        self.model_dir = Path(model_dir)
        if not (self.model_dir / "config.json").is_file():
            raise FileNotFoundError(
                f"{self.model_dir}: no SAM3 model here (config.json missing); put the folder"
                " written by Sam3Model.save_pretrained and its tokenizer's save_pretrained"
                " there (weights are never downloaded)"
            )
        try:
            import torch
            from transformers import AutoTokenizer, Sam3Model
        except ImportError as e:
            raise ImportError(f"the sam3 segmenter needs transformers: {INSTALL_HINT}") from e
        self._torch = torch
        try:
            self.model = Sam3Model.from_pretrained(self.model_dir, local_files_only=True).eval()
            self.tokenizer = AutoTokenizer.from_pretrained(self.model_dir, local_files_only=True)
        except (OSError, ValueError) as e:
            raise ValueError(f"{self.model_dir}: not a complete SAM3 model folder: {e}") from e
        config = self.model.config
        self.image_size = int(config.vision_config.backbone_config.image_size)
        self.text_length = int(config.text_config.max_position_embeddings)
        self.threshold = threshold
        self.mask_threshold = mask_threshold

    def segment(self, rgb: NDArray[np.uint8], prompt: str) -> list[Mask]:
        """Instances of `prompt` with score above the threshold, best first."""
        torch = self._torch
        functional = torch.nn.functional
        if rgb.ndim != 3 or rgb.shape[2] != 3:
            raise ValueError(f"expected an (H, W, 3) RGB image, got shape {rgb.shape}")
        h, w = rgb.shape[:2]
        image = torch.from_numpy(np.ascontiguousarray(rgb)).permute(2, 0, 1)[None].float()
        size = (self.image_size, self.image_size)
        pixels = functional.interpolate(image / 255.0, size=size, mode="bilinear")
        pixels = (pixels - 0.5) / 0.5
        text = self.tokenizer(
            [prompt],
            padding="max_length",
            max_length=self.text_length,
            truncation=True,
            return_tensors="pt",
        )
        with torch.no_grad():
            out = self.model(
                pixel_values=pixels,
                input_ids=text["input_ids"],
                attention_mask=text["attention_mask"],
            )
            scores = (out.pred_logits[0].sigmoid() * out.presence_logits[0].sigmoid()).numpy()
            probs = functional.interpolate(out.pred_masks, size=(h, w), mode="bilinear")
            masks = (probs[0].sigmoid() > self.mask_threshold).numpy()
        found = [
            Mask.from_bool(masks[i], float(scores[i]), prompt)
            for i in np.argsort(-scores)
            if scores[i] > self.threshold and masks[i].any()
        ]
        return found
