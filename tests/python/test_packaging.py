"""The Python package as users install it: the ctypes structs against the C header, the
version, the wheel (platform tag, stripped library, installed without cargo) and the sdist
(the Rust sources inside; a clear message without cargo, a working build with it)."""
import os
import shutil
import subprocess
import sys
import tarfile
import zipfile
from pathlib import Path

import pytest

import octocell
from octocell import _ffi

ROOT = Path(__file__).resolve().parents[2]
WORK = ROOT / "build" / "python-packaging"


def test_ctypes_structs_match_the_header(tmp_path):
    """sizeof and every field's offset of octocell_options and octocell_neighbor_list, from a
    C compiler reading include/octocell.h, against the ctypes mirrors."""
    lines = ["#include <stddef.h>", "#include <stdio.h>", '#include "octocell.h"', "int main(void) {"]
    for struct, mirror in (("octocell_options", _ffi.Options), ("octocell_neighbor_list", _ffi.List)):
        lines.append(f'printf("{struct} size %zu\\n", sizeof(struct {struct}));')
        for name, _ in mirror._fields_:
            lines.append(f'printf("{struct} {name} %zu\\n", offsetof(struct {struct}, {name}));')
    lines += ["return 0;", "}"]
    source = tmp_path / "layout.c"
    source.write_text("\n".join(lines))
    exe = tmp_path / "layout"
    subprocess.run(["cc", "-std=c99", "-I", str(ROOT / "include"), str(source), "-o", str(exe)], check=True)
    from_c = subprocess.run([str(exe)], capture_output=True, text=True, check=True).stdout.split("\n")
    from_ctypes = []
    for struct, mirror in (("octocell_options", _ffi.Options), ("octocell_neighbor_list", _ffi.List)):
        from_ctypes.append(f"{struct} size {_ffi.ctypes.sizeof(mirror)}")
        from_ctypes += [f"{struct} {name} {getattr(mirror, name).offset}" for name, _ in mirror._fields_]
    assert from_c[:-1] == from_ctypes
    # Every field of the header's structs is mirrored: their counts of ';' inside the braces.
    header = (ROOT / "include" / "octocell.h").read_text()
    for struct, mirror in (("octocell_options", _ffi.Options), ("octocell_neighbor_list", _ffi.List)):
        body = header.split(f"typedef struct {struct} {{", 1)[1].split(f"}} {struct};", 1)[0]
        fields = [line for line in body.splitlines() if line.strip().endswith(";") and not line.strip().startswith("*")]
        assert len(fields) == len(mirror._fields_), struct


def test_version_is_the_library_and_the_crate():
    cargo = (ROOT / "Cargo.toml").read_text()
    crate = cargo.split("[workspace.package]", 1)[1].split('version = "', 1)[1].split('"', 1)[0]
    assert octocell.__version__ == octocell.library_version() == crate
    assert (Path(octocell.__file__).parent / "py.typed").is_file()


def run(args, **kwargs):
    return subprocess.run(args, capture_output=True, text=True, **kwargs)


def without_cargo():
    """The environment of a machine without Rust: PATH without any folder holding cargo, and a
    HOME without ~/.cargo (where the build looks too)."""
    keep = [d for d in os.environ["PATH"].split(os.pathsep) if d and not (Path(d) / "cargo").exists()]
    home = WORK / "home-without-cargo"
    home.mkdir(parents=True, exist_ok=True)
    env = dict(os.environ, PATH=os.pathsep.join(keep), HOME=str(home))
    env.pop("OCTOCELL_LIBRARY", None)
    assert shutil.which("cargo", path=env["PATH"]) is None
    return env


@pytest.fixture(scope="module")
def dist():
    """The wheel and the sdist, built as `python -m build` builds them."""
    out = WORK / "dist"
    shutil.rmtree(out, ignore_errors=True)
    built = run([sys.executable, "-m", "build", "--no-isolation", "--sdist", "--wheel", "--outdir", str(out),
                 str(ROOT / "python")])
    assert built.returncode == 0, built.stdout[-3000:] + built.stderr[-3000:]
    (wheel,) = out.glob("*.whl")
    (sdist,) = out.glob("*.tar.gz")
    return wheel, sdist


def fresh_venv(name):
    venv = WORK / name
    shutil.rmtree(venv, ignore_errors=True)
    # The system's numpy is visible (no download); octocell itself comes from the venv.
    subprocess.run([sys.executable, "-m", "venv", "--system-site-packages", str(venv)], check=True)
    return venv / "bin" / "python"


CHECK = (
    "import numpy as np, octocell, octocell._ffi as f; "
    "i, j = octocell.neighbor_list('ij', positions=np.zeros((1, 3)), cell=np.eye(3) * 0.9, pbc=True, cutoff=1.0); "
    "print(len(i), f.lib._name)"
)


def test_wheel_is_platform_tagged_stripped_and_installs_without_cargo(dist):
    wheel, _ = dist
    import sysconfig

    platform = sysconfig.get_platform().replace("-", "_").replace(".", "_")
    assert wheel.name == f"octocell-{octocell.__version__}-py3-none-{platform}.whl"
    with zipfile.ZipFile(wheel) as z:
        names = z.namelist()
        assert "octocell/liboctocell.so" in names and "octocell/py.typed" in names and "octocell/_ffi.py" in names
        library = z.read("octocell/liboctocell.so")
        assert "Root-Is-Purelib: false" in z.read(f"octocell-{octocell.__version__}.dist-info/WHEEL").decode()
    extracted = WORK / "liboctocell-of-the-wheel.so"
    extracted.write_bytes(library)
    sections = run(["readelf", "-S", "-W", str(extracted)], check=True).stdout
    assert ".symtab" not in sections and ".debug_info" not in sections, "the library is not stripped"
    print(f"wheel {wheel.name}: liboctocell.so {len(library) / 1e6:.1f} MB stripped")
    python = fresh_venv("venv-wheel")
    env = without_cargo()
    installed = run([str(python), "-m", "pip", "install", "--no-index", "--no-deps", "--ignore-installed", str(wheel)], env=env)
    assert installed.returncode == 0, installed.stderr
    used = run([str(python), "-c", CHECK], env=env, cwd=WORK)
    assert used.returncode == 0, used.stderr
    count, library_path = used.stdout.split()
    assert count == "6" and library_path.startswith(str(WORK / "venv-wheel")), used.stdout


def test_sdist_carries_the_rust_sources_and_needs_cargo(dist):
    _, sdist = dist
    with tarfile.open(sdist) as t:
        names = {n.split("/", 1)[1] for n in t.getnames() if "/" in n}
    for needed in ("setup.py", "pyproject.toml", "octocell/__init__.py", "octocell/py.typed", "rust/Cargo.toml",
                   "rust/Cargo.lock", "rust/src/lib.rs", "rust/c_api/Cargo.toml", "rust/c_api/build.rs",
                   "rust/c_api/src/lib.rs", "rust/LICENSE-MIT", "rust/LICENSE-APACHE"):
        assert needed in names, needed
    python = fresh_venv("venv-sdist")
    # Without cargo: the message says what is missing.
    env = without_cargo()
    failed = run([str(python), "-m", "pip", "install", "--no-build-isolation", "--no-deps", "--ignore-installed", str(sdist)], env=env)
    assert failed.returncode != 0
    assert "building from source needs Rust's cargo" in failed.stdout + failed.stderr
    # With cargo: it builds (into a target folder kept between runs) and works.
    env = dict(os.environ, CARGO_TARGET_DIR=str(WORK / "sdist-target"))
    built = run([str(python), "-m", "pip", "install", "--no-build-isolation", "--no-deps", "--ignore-installed", str(sdist)], env=env)
    assert built.returncode == 0, built.stdout[-3000:] + built.stderr[-3000:]
    used = run([str(python), "-c", CHECK], env=dict(os.environ), cwd=WORK)
    assert used.returncode == 0 and used.stdout.split()[0] == "6", used.stderr
    assert used.stdout.split()[1].startswith(str(WORK / "venv-sdist")), used.stdout
