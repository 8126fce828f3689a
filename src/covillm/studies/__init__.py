"""Studies on the twin that reproduce the paper's figures (camera-height range per part)."""
