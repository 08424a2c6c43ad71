#!/usr/bin/env python3
"""Runs the README's examples as a user would: each ```python block with the installed octocell
package, each ```c block compiled with every warning an error against the cargo build of the C
library, and run. (The ```rust blocks are doctests of the crate: `cargo test --doc`.) Fails on
the first example that does not build or run."""
import re
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def blocks(language):
    text = (ROOT / "README.md").read_text()
    return re.findall(rf"^```{language}\n(.*?)^```$", text, flags=re.S | re.M)


def main():
    ran = 0
    with tempfile.TemporaryDirectory() as tmp:
        for n, code in enumerate(blocks("python")):
            out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp)
            if out.returncode != 0:
                sys.exit(f"README python example {n + 1} failed:\n{code}\n{out.stderr}")
            print(f"python example {n + 1}: ok ({out.stdout.strip().splitlines()[0] if out.stdout.strip() else ''})")
            ran += 1
        lib = ROOT / "target" / "release"
        for n, code in enumerate(blocks("c")):
            source, exe = Path(tmp) / f"example{n}.c", Path(tmp) / f"example{n}"
            source.write_text(code)
            build = subprocess.run(["cc", "-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", f"-I{ROOT / 'include'}",
                                    str(source), f"-L{lib}", "-loctocell", f"-Wl,-rpath,{lib}", "-o", str(exe)],
                                   capture_output=True, text=True)
            if build.returncode != 0:
                sys.exit(f"README C example {n + 1} does not build:\n{code}\n{build.stderr}")
            out = subprocess.run([str(exe)], capture_output=True, text=True)
            if out.returncode != 0:
                sys.exit(f"README C example {n + 1} failed:\n{out.stderr}")
            print(f"C example {n + 1}: ok ({len(out.stdout.splitlines())} lines of output)")
            ran += 1
    if ran == 0:
        sys.exit("no README example found")
    print(f"README examples: {ran} ran (the Rust ones are doctests)")


if __name__ == "__main__":
    main()
