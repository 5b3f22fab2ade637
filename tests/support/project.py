"""Where the repository is, for tests in any folder under tests/ (one definition, not a
`parents[N]` per folder depth)."""

from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
