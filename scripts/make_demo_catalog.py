"""Regenerate the generated parts of the demo catalog (catalogs/demo)."""
from __future__ import annotations

from pathlib import Path

from analyzer.shapes import Coin

OUT = Path(__file__).resolve().parent.parent / "catalogs" / "demo"


def main() -> None:
    OUT.mkdir(parents=True, exist_ok=True)
    Coin().mesh().export(OUT / "coin.stl")


if __name__ == "__main__":
    main()
