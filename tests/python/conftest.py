# The Python module's tests: run by ctest (tests/CMakeLists.txt) with PYTHONPATH at the build
# tree's module and ELGEN_ELSIM / ELGEN_ELGEN naming the programs whose output the module's must
# equal.
import os
import subprocess

import pytest

SOURCE = os.path.normpath(os.path.join(os.path.dirname(__file__), "..", ".."))


def model_path(name):
    """A shipped model file, or a test model (tests/models)."""
    for d in ("models", os.path.join("tests", "models")):
        p = os.path.join(SOURCE, d, name + ".toml")
        if os.path.exists(p):
            return p
    raise FileNotFoundError(name)


def program(which):
    p = os.environ.get("ELGEN_" + which.upper())
    if not p:
        pytest.skip(f"ELGEN_{which.upper()} names no program (run these tests through ctest)")
    return p


def elsim(*arguments, check=True):
    """elsim's (status, standard output, standard error)."""
    p = subprocess.run([program("elsim")] + [str(a) for a in arguments], capture_output=True)
    if check and p.returncode != 0:
        raise AssertionError(f"elsim {' '.join(map(str, arguments))}: {p.returncode}: {p.stderr.decode()}")
    # Without its notes that a model file is compiled (the module says them apart from errors).
    err = "".join(line for line in p.stderr.decode().splitlines(True)
                  if not line.startswith("elsim: compiling ") and " is rebuilt: " not in line)
    return p.returncode, p.stdout.decode(), err


def elgen_program(*arguments):
    p = subprocess.run([program("elgen")] + [str(a) for a in arguments], capture_output=True)
    return p.returncode, p.stdout.decode(), p.stderr.decode()


def read_bytes(path):
    with open(path, "rb") as f:
        return f.read()
