"""Builds liboctocell with cargo and ships it inside the package (no compiled extension)."""
import shutil
import subprocess
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py

ROOT = Path(__file__).resolve().parent.parent


class BuildWithLibrary(build_py):
    def run(self):
        subprocess.check_call(["cargo", "build", "--release", "-p", "octocell-c"], cwd=ROOT)
        super().run()
        target = Path(self.build_lib) / "octocell"
        target.mkdir(parents=True, exist_ok=True)
        shutil.copy2(ROOT / "target" / "release" / "liboctocell.so", target / "liboctocell.so")


setup(cmdclass={"build_py": BuildWithLibrary})
