"""Where the package's data files are: the MJCF models, the saved Eq. 8 profiles and the
gait library.

In the repository they live at the top level, `models/`, `profiles/` and `gaits/`, beside
the package; an installed package (wheel, sdist, `pip install .`) carries them inside itself
as `pd_mujoco/models/`, `pd_mujoco/profiles/` and `pd_mujoco/gaits/` (pyproject.toml maps
the folders into the package). Both are found through `importlib.resources`; a source checkout or an
editable install, whose package folder has no copy, falls back to the folders beside it.
When the package is imported from a zip file, the folder is copied once into a temporary
directory (removed when the process exits), since MuJoCo reads models from real files.

    import mujoco, pd_mujoco
    model = mujoco.MjModel.from_xml_path(str(pd_mujoco.model_path()))   # the paper's values
    python -m mujoco.viewer --mjcf "$(python -c 'import pd_mujoco; print(pd_mujoco.model_path())')"
"""

from __future__ import annotations

import atexit
import functools
import shutil
import tempfile
from importlib import resources
from pathlib import Path

__all__ = ["models_dir", "model_path", "profiles_dir", "profile_path", "gaits_dir"]


def _copy_tree(source, target: Path) -> None:
    target.mkdir(exist_ok=True)
    for item in source.iterdir():
        if item.is_dir():
            _copy_tree(item, target / item.name)
        else:
            (target / item.name).write_bytes(item.read_bytes())


@functools.cache
def _data_dir(name: str) -> Path:
    packaged = resources.files("pd_mujoco") / name
    if packaged.is_dir():
        if isinstance(packaged, Path):
            return packaged
        tmp = Path(tempfile.mkdtemp(prefix=f"pd_mujoco-{name}-"))
        atexit.register(shutil.rmtree, tmp, ignore_errors=True)
        _copy_tree(packaged, tmp)
        return tmp
    beside = Path(__file__).resolve().parent.parent / name
    if not beside.is_dir():
        raise FileNotFoundError(f"pd_mujoco's {name}/ is neither in the installed package nor at {beside}")
    return beside


def models_dir() -> Path:
    """The folder holding scene.xml and pd_viscoelastic.xml (a real directory)."""
    return _data_dir("models")


def model_path() -> Path:
    """The scene's MJCF file, models/scene.xml (robot at the paper's values, floor, cameras).

    `build_model` loads this file and writes `Params` and the contact settings into it; on
    its own (`mujoco.MjModel.from_xml_path`, the viewer) it is the viscoelastic robot at the
    paper's Section V values.
    """
    return models_dir() / "scene.xml"


def profiles_dir() -> Path:
    """The folder of saved profile files (JSON, as `scripts/run_cycle.py --profile` reads)."""
    return _data_dir("profiles")


def profile_path(name: str = "paper_setting") -> Path:
    """profiles/<name>.json; ValueError naming the known ones if there is none."""
    path = profiles_dir() / f"{name}.json"
    if not path.is_file():
        known = sorted(p.stem for p in profiles_dir().glob("*.json"))
        raise ValueError(f"no profile {name!r}; known: {', '.join(known)}")
    return path


def gaits_dir() -> Path:
    """The gait library's folder: the study's optima as gait files (`pd_mujoco.design.library`)."""
    return _data_dir("gaits")
