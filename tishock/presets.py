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
        "purpose": "for studies: fronts, speeds and the late (8-10 ns) states within a few % of the "
                   "finest runs; the narrow early (3 ns) peak under-resolved in 2D (the largest "
                   "difference from Table 1)",
        1: {"D_um": 0.1, "precision": "f64"},
        2: {"D_um": 1.0, "precision": "f64"},
        "cost": {},
    },
    "paper": {
        "purpose": "the paper's resolution (D = 0.25 um in 2D, 2.4 million particles in the full slab); "
                   "meant for a GPU",
        1: {"D_um": 0.05, "precision": "f64"},
        2: {"D_um": 0.25, "precision": "f64"},
        "cost": {2: "not run by the study: the half slab is 1.22 million particles x 3,205 steps; at "
                    "6e12 W/cm^2, alone, with the stick face of earlier versions (docs/speed.md): step loop "
                    "1,049 s (17.5 min) on 2 CPU cores, f64, midpoint integrator, peak memory 908 MiB, Table 1 "
                    "within 4.2 %; with the slip face (the default, docs/tension.md) Table 1 within 6.0 % "
                    "(8 ns plastic P), and the 7e12 run reaches 12 ns"},
    },
}


def options(name: str, dim: int) -> dict:
    """The scene/runtime options of preset `name` for a dim-D scene."""
    if name not in PRESETS:
        raise ValueError(f"preset={name!r} is not known; choose one of {', '.join(PRESETS)}")
    return dict(PRESETS[name][dim])
