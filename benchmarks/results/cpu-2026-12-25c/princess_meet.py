"""settle_matrix.py with every princess seam meeting the armhole at parameter T of its curve from the underarm.

    python princess_meet.py T --out F --templates T --bodies B   (T overrides the design's princess_armhole)

The 0.65 rows of meet_0.65.jsonl ran at 69e813a, where the parameter was the constant designs.PRINCESS_ARMHOLE_T
(0.45) that this script then replaced; from 0.55 on, the design parameter is overridden as below.
"""
import sys
from pathlib import Path

from tailor_warp.garments import designs

meet = float(sys.argv.pop(1))
drawn = designs.top
designs.FAMILIES["top"] = lambda sizes, name, category, design, hem_y=None: drawn(sizes, name, category, design | {"princess_armhole": meet}, hem_y)
sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
import settle_matrix

settle_matrix.main()
