"""Start-up of the ``vborders`` CLI as whole processes, before and after lazy imports.

"Before" is the source tree of a git revision (``--before-ref``, default the last commit
before the CLI imported lazily), extracted with ``git archive`` into a temporary folder;
"after" is this checkout's ``src``. Each command runs as a fresh ``python`` process with
that tree first on ``PYTHONPATH`` (same interpreter, same installed libraries), before and
after alternating, ``--repeats`` times; the median wall time of each is reported with the
ratio before / after. The map for ``map info`` is a real shared map (Willow Garage) scaled to
1000 x 1700 cells. On a shared 2-core machine absolute times are noisy: compare the ratios
of one run. Prints one line per figure and, last, one JSON object.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tarfile
import tempfile
import time
from pathlib import Path

import numpy as np
from PIL import Image

ROOT = Path(__file__).resolve().parents[1]
SHARED_MAPS = ROOT.parent / "shared" / "data" / "maps"
#: The last commit whose CLI imported every sub-command's libraries before parsing.
BEFORE_REF = "b8e5b5c"
LAUNCH = "import sys; from virtual_borders.cli.app import main; sys.exit(main(sys.argv[1:]))"


def _extract(ref: str, into: Path) -> Path:
    """The ``src`` tree of git revision ``ref``, extracted under ``into``."""
    archive = into / "src.tar"
    with archive.open("wb") as out:
        subprocess.run(["git", "archive", ref, "src"], cwd=ROOT, stdout=out, check=True)
    with tarfile.open(archive) as tar:
        tar.extractall(into, filter="data")
    return into / "src"


def _big_map(folder: Path, width: int = 1000, height: int = 1700) -> Path:
    """A 1000 x 1700 map_server map: the Willow Garage map scaled (nearest neighbour)."""
    with Image.open(SHARED_MAPS / "willow_garage" / "willow-2010-02-18-0.10.pgm") as img:
        big = img.convert("L").resize((width, height), Image.Resampling.NEAREST)
    big.save(folder / "big.pgm")
    yaml_path = folder / "big.yaml"
    yaml_path.write_text(
        "image: big.pgm\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\nnegate: 0\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.196\n"
    )
    assert np.asarray(big).shape == (height, width)
    return yaml_path


def _seconds(src: Path, argv: list[str]) -> float:
    env = {**os.environ, "PYTHONPATH": str(src)}
    start = time.perf_counter()
    done = subprocess.run(
        [sys.executable, "-c", LAUNCH, *argv], env=env, capture_output=True, check=False
    )
    seconds = time.perf_counter() - start
    if done.returncode not in (0, 2):
        raise RuntimeError(f"{argv} failed: {done.stderr.decode()[-500:]}")
    return seconds


_RSS = (
    "import resource, sys; from virtual_borders.cli.app import main; main(sys.argv[1:]); "
    "print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss, file=sys.stderr)"
)


def _peak_rss_mb(src: Path, argv: list[str]) -> float:
    """Peak resident memory (MB) of one process running ``vborders argv``."""
    env = {**os.environ, "PYTHONPATH": str(src)}
    done = subprocess.run(
        [sys.executable, "-c", _RSS, *argv], env=env, capture_output=True, text=True, check=True
    )
    return int(done.stderr.strip().splitlines()[-1]) / 1024


def _python_s() -> float:
    start = time.perf_counter()
    subprocess.run([sys.executable, "-c", "pass"], check=True)
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--before-ref", default=BEFORE_REF)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        before_src = _extract(args.before_ref, Path(tmp))
        after_src = ROOT / "src"
        big = _big_map(Path(tmp))
        commands = {
            "help": ["--help"],
            "plan_help": ["plan", "--help"],
            "teach_help": ["teach", "--help"],
            "detect_help": ["detect", "--help"],
            "bad_argument": ["plan", "--from", "x"],
            "map_info_1000x1700": ["map", "info", str(big)],
        }
        figures: dict[str, float] = {}
        for name, argv in commands.items():
            times: dict[str, list[float]] = {"before": [], "after": []}
            for _ in range(args.repeats):
                times["before"].append(_seconds(before_src, argv))
                times["after"].append(_seconds(after_src, argv))
            before = statistics.median(times["before"])
            after = statistics.median(times["after"])
            figures[f"{name}_before_s"] = round(before, 3)
            figures[f"{name}_after_s"] = round(after, 3)
            figures[f"{name}_ratio"] = round(before / after, 1)
            print(
                f"vborders {' '.join(argv[:2])}: before {before:.3f} s, after {after:.3f} s "
                f"(median of {args.repeats}), {before / after:.1f} x faster"
            )
        for label, src in (("before", before_src), ("after", after_src)):
            rss = _peak_rss_mb(src, ["map", "info", str(big)])
            figures[f"map_info_1000x1700_peak_rss_{label}_mb"] = round(rss, 1)
            print(f"vborders map info (1000 x 1700), peak memory {label}: {rss:.0f} MB")
        floor = statistics.median(_python_s() for _ in range(args.repeats))
        figures["python_pass_s"] = round(floor, 3)
        print(f"python -c pass (the interpreter alone): {floor:.3f} s")
    print(json.dumps({"before_ref": args.before_ref, **figures}))


if __name__ == "__main__":
    main()
