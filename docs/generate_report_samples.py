"""Regenerate the report samples of docs/report.md: python docs/generate_report_samples.py

Writes docs/report_ftp75.txt, the plain output of `hybrid-hev run ftp75` at 100 columns, and three of
the `compare ftp75 --plot` figures into docs/figures/ (hybrid (a) over the ICE car (b), 80 dpi).
Needs the `plot` extra.
"""

import contextlib
import io
import os
from pathlib import Path

import hybrid_hev as hh
from hybrid_hev.cli import main as cli
from hybrid_hev.export import write_text_atomic
from hybrid_hev.plots import write_figures

DOCS = Path(__file__).resolve().parent
WIDTH = 100
FIGURES = ("mode_timeline", "clutch_durations", "soc")


def main() -> None:
    os.environ["COLUMNS"] = str(WIDTH)
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        status = cli(["run", "ftp75", "--plain"])
    if status != 0:
        raise SystemExit(status)
    write_text_atomic(DOCS / "report_ftp75.txt", out.getvalue())
    panels = [("(a) hybrid", hh.simulate("ftp75")), ("(b) ice", hh.simulate("ftp75", strategy="ice"))]
    for path in write_figures(panels, DOCS / "figures", prefix="ftp75_", dpi=80, names=FIGURES):
        print(f"{path.relative_to(DOCS.parent)}: {path.stat().st_size} bytes")
    print(f"docs/report_ftp75.txt: {len(out.getvalue().splitlines())} lines")


if __name__ == "__main__":
    main()
