#!/usr/bin/env bash
# The reduced copies of the figures that ../README.md shows ("Figures"), made from fresh runs:
#
#   source ros2_ws/install/setup.bash && bash src/mwm_cycles/doc/make_figures.sh   # ~2 min
#
# Mode B offline in both drive modes (mwm-sim run), their overlay (mwm-plot overlay: the same
# figure run_cycle.sh draws from its live runs, which equal the offline runs in the lockstep)
# and the chart of mwm-sim compare; each PNG scaled to 1100 px and reduced to 64 colours, so
# that the copies stay small (about 250 kB together). The full figures are 2200 px wide + PDF.
set -euo pipefail
doc="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
mwm-sim run mode_b --out "$tmp/mode_b-normal" --quiet >/dev/null
mwm-sim run mode_b --drive-mode optimal --out "$tmp/mode_b-optimal" --quiet >/dev/null
(cd "$tmp" && mwm-plot overlay mode_b-normal mode_b-optimal --out . >/dev/null)
# exit 1 = a run did not complete (it is marked in the chart): the chart is still written
(cd "$tmp" && mwm-sim compare --out compare >/dev/null) || [ $? -eq 1 ]
python - "$doc" "$tmp" <<'PY'
import sys
from pathlib import Path

from PIL import Image

doc, tmp = Path(sys.argv[1]), Path(sys.argv[2])
for src, name in (
    ("mode_b-normal/plots/time.png", "mode_b-normal-time.png"),
    ("mode_b-overlay-time.png", "mode_b-overlay-time.png"),
    ("compare/compare.png", "compare.png"),
):
    with Image.open(tmp / src) as im:
        small = im.convert("RGB").resize((1100, round(im.height * 1100 / im.width)), Image.LANCZOS)
        small.quantize(64).save(doc / name, optimize=True)
    print(f"{doc / name}: {(doc / name).stat().st_size // 1024} kB")
PY
