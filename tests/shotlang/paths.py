"""Paths of the repository's example scripts, independent of the directory pytest runs from."""

from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES_DIR = ROOT / 'examples'
E3_PATH = EXAMPLES_DIR / 'e3_dolly_zoom.yaml'
