"""Run one example (python/examples/NAME.py OUT --small) and check that the
figures it reports ("figure: PATH" lines) exist and are PNG files."""

import subprocess
import sys

from common import SKIP, require

require("grainwave", "numpy", "matplotlib")
example, out = sys.argv[1], sys.argv[2]
if example.split("/")[-1].startswith("_"):
    print("skipped: %s is a helper, not an example" % example)
    sys.exit(SKIP)
run = subprocess.run([sys.executable, example, out, "--small"], capture_output=True, text=True)
sys.stdout.write(run.stdout)
sys.stderr.write(run.stderr)
if run.returncode != 0:
    print("FAILED: %s exited with %d" % (example, run.returncode))
    sys.exit(1)
figures = [line[len("figure: "):] for line in run.stdout.splitlines() if line.startswith("figure: ")]
bad = []
for path in figures:
    try:
        with open(path, "rb") as f:
            if f.read(8) != b"\x89PNG\r\n\x1a\n":
                bad.append(path + " (not a PNG)")
    except OSError as e:
        bad.append("%s (%s)" % (path, e))
if not figures or bad:
    print("FAILED: figures %s; bad: %s" % (figures, bad))
    sys.exit(1)
print("%d figures: %s" % (len(figures), ", ".join(figures)))
