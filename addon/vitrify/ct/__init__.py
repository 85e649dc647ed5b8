"""Grains from CT volumes: reading slice stacks and volume files (``volume``),
segmenting and splitting touching grains (``segment``), and the grain library of
decimated surfaces (``grain_library``). NumPy, SciPy and scikit-image; no ``bpy``."""
