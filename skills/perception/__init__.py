"""Perception adapters: segmenters and pose estimators behind the protocols in `types`."""
