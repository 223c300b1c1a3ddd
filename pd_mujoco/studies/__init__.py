"""The studies: one module (or package) per study, each owning its summary record (a
typed `Record` with `to_dict` / `from_dict`), its result-folder writing and its results
page. `record` is the base (the kinds, the one strict-JSON writer, `load`), `pages` the
markdown pieces, `report` the results pages of saved runs.

- `crossval`: MuJoCo against the exact reference (`scripts/crossval.py`);
- `section_v`: the paper's Section V closed loop (`scripts/run_cycle.py`);
- `dynamics`: the Section IV sweeps and maps (`scripts/bifurcation.py`);
- `gaits`: the gait design study (`scripts/optimize_gait.py`);
- `atlas`: the parameter atlas (`scripts/atlas.py info --json`);
- `speed`: speed on command on tiled floors (`scripts/track_speed.py`);
- `codesign`: the joint's k and c co-designed with the gait (`scripts/codesign.py`).

May import: the base modules, targets, engines, control, analysis, design, atlas (data
flows params -> targets -> engines -> control -> analysis / design / atlas -> studies /
envs / viz -> cli; studies, envs and viz import none of each other); imported by cli only.
"""

from . import atlas, codesign, crossval, dynamics, gaits, section_v, speed  # each registers its record's kind

__all__ = ["atlas", "codesign", "crossval", "dynamics", "gaits", "section_v", "speed"]
