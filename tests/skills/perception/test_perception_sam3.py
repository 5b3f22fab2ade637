"""The sam3 segmenter on a tiny random SAM3 built offline: real loading and inference code.

The model is random, so the test checks the contract (types, shapes, order, thresholds,
local-only loading, clear errors), not segmentation quality.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch
from tokenizers import Tokenizer, models, pre_tokenizers
from transformers import PreTrainedTokenizerFast, Sam3Config, Sam3Model

from skills.perception.sam3 import Sam3Segmenter
from skills.perception.service import PerceptionClient
from skills.perception.service_server import make_server, serve_in_thread

WORDS = ["[PAD]", "[UNK]", "red", "blue", "lego", "brick", "peg", "orange"]


def tiny_sam3(folder: Path) -> Path:
    """A ~270k-parameter SAM3 and a word-level tokenizer, saved like a real model folder."""
    torch.manual_seed(0)
    hidden = {"hidden_size": 32, "num_attention_heads": 2, "intermediate_size": 64}
    config = Sam3Config(
        vision_config={
            "backbone_config": {
                "model_type": "sam3_vit_model",
                "num_hidden_layers": 2,
                "image_size": 56,
                "patch_size": 14,
                "window_size": 2,
                "global_attn_indexes": [1],
                "pretrain_image_size": 28,
                **hidden,
            },
            "fpn_hidden_size": 32,
            "backbone_feature_sizes": [[16, 16], [8, 8], [4, 4]],
        },
        text_config={
            "vocab_size": len(WORDS),
            "projection_dim": 32,
            "num_hidden_layers": 1,
            "max_position_embeddings": 32,
            **hidden,
        },
        geometry_encoder_config={"num_layers": 1, **hidden},
        detr_encoder_config={"num_layers": 1, **hidden},
        detr_decoder_config={"num_layers": 1, "num_queries": 10, **hidden},
        mask_decoder_config={"hidden_size": 32, "num_attention_heads": 2},
    )
    Sam3Model(config).save_pretrained(folder)
    vocab = {w: i for i, w in enumerate(WORDS)}
    tok = Tokenizer(models.WordLevel(vocab=vocab, unk_token="[UNK]"))
    tok.pre_tokenizer = pre_tokenizers.Whitespace()
    fast = PreTrainedTokenizerFast(tokenizer_object=tok, unk_token="[UNK]", pad_token="[PAD]")
    fast.save_pretrained(folder)
    return folder


@pytest.fixture(scope="module")
def model_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tiny_sam3(tmp_path_factory.mktemp("sam3"))


def test_segments_with_masks_of_the_image_size_best_first(model_dir: Path) -> None:
    seg = Sam3Segmenter(model_dir, threshold=0.0)
    rgb = np.random.default_rng(0).integers(0, 256, (48, 64, 3), dtype=np.uint8)
    masks = seg.segment(rgb, "red lego brick")
    assert masks, "threshold 0 keeps every non-empty query mask"
    assert len(masks) <= 10  # one per DETR query at most
    scores = [m.score for m in masks]
    assert scores == sorted(scores, reverse=True)
    for m in masks:
        assert m.mask.shape == (48, 64) and m.mask.dtype == np.bool_
        assert 0.0 <= m.score <= 1.0 and m.label == "red lego brick"
        assert m.area > 0


def test_threshold_filters_by_score(model_dir: Path) -> None:
    rgb = np.full((32, 32, 3), 128, dtype=np.uint8)
    everything = Sam3Segmenter(model_dir, threshold=0.0).segment(rgb, "blue peg")
    cut = float(np.median([m.score for m in everything]))
    kept = Sam3Segmenter(model_dir, threshold=cut).segment(rgb, "blue peg")
    assert all(m.score > cut for m in kept)
    assert len(kept) < len(everything)


def test_missing_or_incomplete_folders_say_what_to_do(tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError, match="config.json missing"):
        Sam3Segmenter(tmp_path / "nowhere")
    (tmp_path / "config.json").write_text("{}")
    with pytest.raises(ValueError, match="not a complete SAM3 model folder"):
        Sam3Segmenter(tmp_path)


def test_served_over_loopback_as_in_process(model_dir: Path) -> None:
    rgb = np.random.default_rng(1).integers(0, 256, (40, 40, 3), dtype=np.uint8)
    local = Sam3Segmenter(model_dir, threshold=0.0).segment(rgb, "orange peg")
    server = make_server("sam3", "127.0.0.1", 0, model_dir=model_dir)
    served = server.service.segmenter
    assert isinstance(served, Sam3Segmenter)
    served.threshold = 0.0  # a random model scores ~0.25: keep every query, as `local` does
    serve_in_thread(server)
    try:
        client = PerceptionClient(server.url)
        assert client.health()["backend"] == "sam3"
        remote = client.segment(rgb, "orange peg")
    finally:
        server.shutdown()
        server.server_close()
    assert len(remote) == len(local) > 0
    assert [m.score for m in remote] == pytest.approx([m.score for m in local])
    for a, b in zip(remote, local, strict=True):
        assert np.array_equal(a.mask, b.mask)


def test_sam3_backend_without_a_model_folder_says_so() -> None:
    with pytest.raises(RuntimeError, match="needs --model DIR"):
        make_server("sam3", "127.0.0.1", 0)
