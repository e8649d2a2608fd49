"""Constants of the experiments that the ``slamfd`` command line shows in its help, importable without
numpy or scikit-learn (:mod:`.ablate` and :mod:`.quickstart` re-export them)."""

#: The documented descriptor groups of the ablation (see :mod:`.ablate`). They overlap.
GROUPS: dict[str, tuple[str, ...]] = {
    "counts": ("d3", "d4", "d5", "d7", "d9", "d11", "d13", "d15", "d17", "d19"),
    "cardinals": ("d6", "d8", "d10", "d12", "d14", "d16", "d18", "d20"),
    "parallelism": ("d1", "d17", "d18"),
    "concentricity": ("d2", "d19", "d20"),
    "line-segment": ("d7", "d8"),
    "circle-arc": ("d9", "d10"),
    "smooth-curve": ("d11", "d12"),
    "noisy-curve": ("d13", "d14"),
    "non-qualified": ("d15", "d16"),
}

#: The quickstart's report folder.
QUICKSTART_OUT = "slamfd-quickstart"
#: The quickstart's dataset seed: its environments are none of the presets' (which derive theirs from 0 or
#: 2026).
QUICKSTART_SEED = 2027
