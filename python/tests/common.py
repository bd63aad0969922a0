"""Shared by the Python tests: skip (exit code 77, ctest SKIP_RETURN_CODE)
with a message when the module or a package is missing; paths of the
command-line tool and the sources (set by python/CMakeLists.txt)."""

import os
import subprocess
import sys

SKIP = 77
HERE = os.path.dirname(os.path.abspath(__file__))
SMALL_CASE = os.path.join(HERE, "small.toml")


def skip(message):
    print("skipped: " + message)
    sys.exit(SKIP)


def require(*modules):
    """Import `modules` (names); skip the test when one is missing."""
    loaded = []
    for name in modules:
        try:
            loaded.append(__import__(name, fromlist=["_"]))
        except ImportError as e:
            skip("cannot import %s (%s); build the module (PYTHONPATH=build/python) and install python3-%s"
                 % (name, e, name.split(".")[0]))
    return loaded


def cli():
    path = os.environ.get("GRAINWAVE_CLI", "")
    if not path or not os.path.exists(path):
        skip("GRAINWAVE_CLI does not name the grainwave executable")
    return path


def run_cli(verb, case, out):
    """`grainwave VERB CASE -o OUT -q` by argument vector; raises on failure."""
    subprocess.run([cli(), verb, case, "-o", out, "-q"], check=True, stdout=subprocess.DEVNULL)


class Checks:
    """Counts failed checks; exit code 1 when any failed."""

    def __init__(self):
        self.failed = 0
        self.passed = 0

    def check(self, ok, what):
        if ok:
            self.passed += 1
        else:
            self.failed += 1
            print("FAILED: " + what)

    def finish(self):
        print("%d checks passed, %d failed" % (self.passed, self.failed))
        sys.exit(1 if self.failed else 0)
