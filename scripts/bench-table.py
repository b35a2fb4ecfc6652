#!/usr/bin/env python3
"""Prints the medians of the last `cargo bench -p mirage-core --bench solve` run as Markdown.

Usage: scripts/bench-table.py [CRITERION_DIR]   (default: target/criterion)
"""
import json, pathlib, sys

root = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else "target/criterion")


def median_ms(bench):
    est = json.loads((bench / "new" / "estimates.json").read_text())
    return est["median"]["point_estimate"] / 1e6


rows = {}
for bench in sorted(p.parent.parent for p in root.glob("solve/*/*/new/estimates.json")):
    scene, solver = bench.parent.name.split("_", 1)
    rows.setdefault((scene, solver), {})[bench.name] = median_ms(bench)
print("| scene | solver | 1 pair | 2 pairs | 3 pairs | 4 pairs |")
print("|---|---|---|---|---|---|")
for (scene, solver), ks in sorted(rows.items()):
    cells = " | ".join(f"{ks[k]:.2f} ms" if k in ks else "–" for k in "1234")
    print(f"| {scene} | {solver} | {cells} |")
print()
print("| case | median |")
print("|---|---|")
for bench in sorted(p.parent.parent for p in root.glob("resolve_after_drag/*/*/new/estimates.json")):
    scene, solver = bench.parent.name.split("_", 1)
    print(f"| re-solve after a 5 cm drag, {scene}, {solver}, {bench.name} pairs | {median_ms(bench):.2f} ms |")
for bench in sorted(p.parent.parent for p in root.glob("trace_path/*/new/estimates.json")):
    scene, kind = bench.name.split("_", 1)
    print(f"| one light path, {scene}, {kind} | {median_ms(bench) * 1e3:.1f} µs |")
for bench in sorted(p.parent.parent for p in root.glob("path_10km/*/new/estimates.json")):
    state, tol = bench.name.split("_", 1)
    print(f"| 10 km path, {state} state, Dormand–Prince {tol} | {median_ms(bench) * 1e3:.1f} µs |")

frames = {}
for bench in sorted(p.parent.parent for p in root.glob("frame_1280x720/*/new/estimates.json")):
    parts = bench.name.split("_")
    if len(parts) != 3:
        continue
    scene, mode, spp = parts
    frames.setdefault(scene, {})[f"{mode}/{spp}"] = median_ms(bench)
if frames:
    print()
    print("| demo | straight | curved | straight 4 spp | curved 4 spp | curved / straight, 4 spp | shimmer 4 spp | curved over the sphere | editor preview 320×180 |")
    print("|---|---|---|---|---|---|---|---|---|")
    cell = lambda v, f="{:.0f} ms": f.format(v) if v else "–"
    for scene, m in sorted(frames.items()):
        s1, c1 = m.get("straight/1spp"), m.get("curved/1spp")
        s4, c4 = m.get("straight/4spp"), m.get("curved/4spp")
        ratio = f"{c4 / s4:.2f}×" if s4 and c4 else "–"
        print(f"| {scene} | {cell(s1)} | {cell(c1)} | {cell(s4)} | {cell(c4)} | {ratio} | {cell(m.get('shimmer/4spp'))} | {cell(m.get('curved-sphere/1spp'))} | {cell(m.get('preview320/1spp'), '{:.1f} ms')} |")

plates = {}
for bench in sorted(p.parent.parent for p in root.glob("plate_1920x1080/*/new/estimates.json")):
    plates[bench.name.split("_")[0]] = median_ms(bench)
if plates:
    print()
    print("| 1920×1080 plate, 4 spp | straight | curved | shimmer |")
    print("|---|---|---|---|")
    print("| plate-road | " + " | ".join(f"{plates[k]:.0f} ms" if k in plates else "–" for k in ("straight", "curved", "shimmer")) + " |")
