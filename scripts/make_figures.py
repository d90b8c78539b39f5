"""Make the README's pictures: docs/robots6-free.png (the eight solutions of the six robots
without their signs), docs/octahedral.png (the octahedral manipulator's six modes) and
docs/campaign.png (the README's campaign: ``locsolve generate campaign --seed 1 --csv``, then
``convert``).

Each is what ``locsolve solve PROBLEM -o RESULT.h5 && locsolve plot RESULT.h5 -o FIGURE`` makes::

    .venv/bin/python scripts/make_figures.py              # write docs/*.png
    .venv/bin/python scripts/make_figures.py --out /tmp   # write /tmp/docs/*.png instead
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
#: (problem, figure under docs/)
FIGURES = (("problems/robots6-free.yaml", "docs/robots6-free.png"),
           ("problems/octahedral.yaml", "docs/octahedral.png"))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT,
                        help="top folder to write docs/ under (default: the repository)")
    args = parser.parse_args(argv)
    from locsolve.cli import main as locsolve

    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp) / "campaign"
        snap = Path(tmp) / "snap.yaml"  # the README's campaign, by its commands
        for command in (["generate", "campaign", "--seed", "1", "--csv", str(folder)],
                        ["convert", str(folder / "ranges.csv"), "--anchors",
                         str(folder / "anchors.csv"), "--dimension", "2", "-o", str(snap)]):
            try:
                locsolve(command, standalone_mode=False)
            except SystemExit as stop:
                if stop.code:
                    return int(stop.code)
        for problem, figure in FIGURES + ((str(snap), "docs/campaign.png"),):
            result = Path(tmp) / (Path(problem).stem + ".h5")
            target = args.out / figure
            target.parent.mkdir(parents=True, exist_ok=True)
            for command in (["solve", str(ROOT / problem), "-o", str(result), "--quiet"],
                            ["plot", str(result), "-o", str(target)]):
                try:
                    locsolve(command, standalone_mode=False)
                except SystemExit as stop:
                    if stop.code:
                        return int(stop.code)
            print(f"{target} ({target.stat().st_size // 1024} kB)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
