"""Figure 'sphere-grid' of the pbrviz gallery, from the public API only.

Usage: python apps/figures/sphere_grid.py [OUT_DIR] [SIZE]    (defaults: out/figures 384)
"""

import sys

from pbrviz.figures import make_figure

if __name__ == "__main__":
    out = sys.argv[1] if len(sys.argv) > 1 else "out/figures"
    size = int(sys.argv[2]) if len(sys.argv) > 2 else 384
    rec = make_figure("sphere-grid", out, size=size)
    print(rec.caption)
    for f in rec.files:
        print("wrote", f)
