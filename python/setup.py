"""Builds liboctocell with cargo and ships it inside a platform wheel (ctypes, no extension).

The wheel is tagged py3-none-<platform>: any Python 3, no Python ABI (the library is loaded with
ctypes), one platform. The library in it is stripped. From a source tree (this folder inside
the octocell repository) or from an sdist (which carries the Rust sources in rust/), the build
needs Rust's cargo; without it, it stops with a message saying so.
"""
import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

from setuptools import Distribution, setup
from setuptools.command.build_py import build_py
from setuptools.command.sdist import sdist

try:
    from setuptools.command.bdist_wheel import bdist_wheel
except ImportError:  # setuptools < 70
    from wheel.bdist_wheel import bdist_wheel

HERE = Path(__file__).resolve().parent
LIBRARY = {"win32": "octocell.dll", "darwin": "liboctocell.dylib"}.get(sys.platform, "liboctocell.so")
# What building octocell-c needs, relative to the workspace root; an sdist copies it to rust/.
RUST_SOURCES = ["Cargo.lock", "src", "c_api/Cargo.toml", "c_api/build.rs", "c_api/src", "include",
                "LICENSE-MIT", "LICENSE-APACHE", "README.md"]


def rust_root():
    """The Rust workspace: the repository around this folder, or rust/ inside an sdist."""
    for root in (HERE.parent, HERE / "rust"):
        if (root / "c_api" / "Cargo.toml").is_file():
            return root
    sys.exit("octocell: no Rust sources found (neither ../c_api nor rust/c_api next to setup.py)")


def cargo():
    found = shutil.which("cargo") or shutil.which(str(Path.home() / ".cargo" / "bin" / "cargo"))
    if not found:
        sys.exit(
            "octocell: building from source needs Rust's cargo (1.89 or later) on PATH, and none was "
            "found. Install Rust (https://rustup.rs), or install a prebuilt octocell wheel for your "
            "platform instead of the sdist."
        )
    return found


class BuildWithLibrary(build_py):
    """build_py, plus `cargo build --release -p octocell-c` and a stripped copy of the library."""

    def run(self):
        root, exe = rust_root(), cargo()
        subprocess.check_call([exe, "build", "--release", "-p", "octocell-c"], cwd=root)
        # cargo's target folder, wherever CARGO_TARGET_DIR or a cargo config puts it.
        meta = json.loads(subprocess.check_output([exe, "metadata", "--no-deps", "--format-version", "1"], cwd=root))
        built = Path(meta["target_directory"]) / "release" / LIBRARY
        super().run()
        target = Path(self.build_lib) / "octocell"
        target.mkdir(parents=True, exist_ok=True)
        shutil.copy2(built, target / LIBRARY)
        strip = shutil.which("strip")
        if strip and sys.platform.startswith("linux"):
            subprocess.check_call([strip, "--strip-unneeded", str(target / LIBRARY)])


class BinaryDistribution(Distribution):
    """A distribution with a native library: built into platlib, its wheel not pure."""

    def has_ext_modules(self):
        return True


class PlatformWheel(bdist_wheel):
    """A wheel for this platform only (it carries a native library), for every Python 3."""

    def get_tag(self):
        _, _, platform = super().get_tag()
        return "py3", "none", platform


class SdistWithRust(sdist):
    """An sdist that carries the Rust sources of octocell-c (in rust/), with a workspace
    manifest of the two crates it needs."""

    def make_release_tree(self, base_dir, files):
        super().make_release_tree(base_dir, files)
        root, rust = HERE.parent, Path(base_dir) / "rust"
        for name in RUST_SOURCES:
            source = root / name
            if source.is_dir():
                shutil.copytree(source, rust / name, ignore=shutil.ignore_patterns("target", "build"))
            elif source.is_file():
                (rust / name).parent.mkdir(parents=True, exist_ok=True)
                shutil.copy2(source, rust / name)
        manifest = (root / "Cargo.toml").read_text()
        manifest = re.sub(r"(?m)^members = .*$", 'members = [".", "c_api"]', manifest)
        manifest = re.sub(r"(?m)^default-members = .*\n", "", manifest)
        manifest = re.sub(r"(?ms)^\[\[bench\]\]\n.*?\n\n", "", manifest)
        (rust / "Cargo.toml").write_text(manifest)


setup(distclass=BinaryDistribution, cmdclass={"build_py": BuildWithLibrary, "bdist_wheel": PlatformWheel, "sdist": SdistWithRust})
