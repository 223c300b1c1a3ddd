"""The wheel's start-up hook: everything else is in pyproject.toml.

`build_py` also writes `_pd_mujoco_hooks.pth` at the root of the build, so an installed
wheel runs `import _pd_mujoco_hooks` at interpreter start-up (see that module: it installs
a finder that registers the Gymnasium ids when `gymnasium` is imported, and imports
nothing else). An editable install skips it: there `import pd_mujoco` registers the ids.
"""

from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py

PTH = "_pd_mujoco_hooks.pth"


class BuildPyWithStartupHook(build_py):
    def run(self):
        super().run()
        if not getattr(self, "editable_mode", False):
            (Path(self.build_lib) / PTH).write_text("import _pd_mujoco_hooks; _pd_mujoco_hooks.install()\n")

    def get_outputs(self, include_bytecode=True):
        outputs = super().get_outputs(include_bytecode)
        if not getattr(self, "editable_mode", False):
            outputs.append(str(Path(self.build_lib) / PTH))
        return outputs


setup(cmdclass={"build_py": BuildPyWithStartupHook})
