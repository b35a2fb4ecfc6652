"""mirage's sky beside Cycles', live: `scripts/compare-cycles.py --sky-table` at a tiny size
for a 30° sun (the sky toward and away from it at 2°, 10°, 30° and 60°, the shadow, the
disc), every ratio within 0.8–1.25. Needs the `mirage` binary: `MIRAGE_BIN`, else `mirage`
on the path.
"""

import csv
import os
import shutil
import subprocess
import sys

import pytest

pytest.importorskip("bpy")
ROOT = os.path.join(os.path.dirname(__file__), "..", "..")


def test_the_sky_of_a_30_degree_sun_stands_beside_cycles(tmp_path):
    binary = os.environ.get("MIRAGE_BIN") or shutil.which("mirage")
    if not binary:
        pytest.skip("no mirage binary (set MIRAGE_BIN)")
    table = tmp_path / "sky.csv"
    subprocess.run(
        [sys.executable, os.path.join(ROOT, "scripts", "compare-cycles.py"), "--mirage", binary,
         "--sky-table", "--width", "48", "--height", "72", "--samples", "16", "--suns", "30",
         "--discs", "30", "--out", str(tmp_path), "--csv", str(table)],
        check=True, capture_output=True)
    with open(table) as f:
        rows = list(csv.DictReader(f))
    quantities = {r["quantity"] for r in rows}
    assert {"sky 2°", "sky 60°", "shadow / lit ground", "disc blue/red"} <= quantities, quantities
    for r in rows:
        ratio = float(r["mirage"]) / float(r["cycles"])
        assert 0.8 <= ratio <= 1.25, r
