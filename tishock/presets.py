"""Named run presets: particle size, precision and CFL number for the diamond scenes.

What each costs and gets wrong is measured by ``tishock tradeoffs`` (docs/tradeoffs.md). Options
given explicitly on the command line win over the preset's.
"""

PRESETS = {
    "quick": {
        "purpose": "a look in about a minute on 2 CPU cores: the wave structure and the sequence of "
                   "events, with the early (3-5 ns) plastic peak under-resolved",
        1: {"D_um": 0.5, "precision": "f32"},
        2: {"D_um": 2.0, "precision": "f32"},
        "cost": {},
    },
    "standard": {
        "purpose": "the default for studies: late states and fronts converged in D, the early peak "
                   "a few % low in 2D",
        1: {"D_um": 0.1, "precision": "f64"},
        2: {"D_um": 1.0, "precision": "f64"},
        "cost": {},
    },
    "paper": {
        "purpose": "the paper's resolution (D = 0.25 um in 2D, 2.4 million particles in the full slab); "
                   "meant for a GPU",
        1: {"D_um": 0.05, "precision": "f64"},
        2: {"D_um": 0.25, "precision": "f64"},
        "cost": {2: "not run here: the half slab is 1.2 million particles; from the bench, about 1.5 h on "
                    "2 CPU cores (see docs/tradeoffs.md)"},
    },
}


def options(name: str, dim: int) -> dict:
    """The scene/runtime options of preset `name` for a dim-D scene."""
    if name not in PRESETS:
        raise ValueError(f"preset={name!r} is not known; choose one of {', '.join(PRESETS)}")
    return dict(PRESETS[name][dim])
