"""``python -m wiping.scene``: regenerate the static scene files ``models/scene*.xml``."""

from wiping.scene.builder import main

main()
