"""The default gait run as a newcomer types it: `python scripts/optimize_gait.py --out runs/gaits`
(0.45 N m, the motor's defaults, warm-started from the shipped gait library), its wall time
and its answers beside the library's (the five-bound study's, the faster of two seeds).

Prints the wall time with the load averages before and after (the machine is shared), and
per design the default run's settled speed over the library's: the issue asks for under
2 minutes and a ratio of at least 0.99 for every design.

    python benchmarks/bench_default_run.py [--runs N]
"""

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _common import parser, tee_output

from pd_mujoco.design.library import library

ROOT = Path(__file__).resolve().parents[1]


def main() -> int:
    ap = parser(__doc__)
    ap.add_argument("--runs", type=int, default=1, help="default runs to time (default 1)")
    args = ap.parse_args()
    tee_output("bench_default_run", not args.no_save)
    shipped = {e.gait.design: e for e in library() if e.objective == "settled" and e.torque_limit_Nm == 0.45}
    for k in range(args.runs):
        with tempfile.TemporaryDirectory() as tmp:
            out = Path(tmp) / "run"
            load0 = os.getloadavg()
            t0 = time.perf_counter()
            done = subprocess.run(
                [sys.executable, str(ROOT / "scripts" / "optimize_gait.py"), "--out", str(out), "--quiet"],
                capture_output=True,
                text=True,
                env={**os.environ, "MUJOCO_GL": "egl"},
            )
            wall = time.perf_counter() - t0
            load1 = os.getloadavg()
            if done.returncode != 0:
                print(done.stderr, file=sys.stderr)
                return 1
            s = json.loads((out / "summary.json").read_text())
        print(
            f"run {k + 1}: {wall:.1f} s wall (target < 120 s); load average {load0[0]:.2f} before, {load1[0]:.2f} after"
        )
        for design, v in s["designs"].items():
            (lv,) = v["levels"]
            speed = lv["best"]["speed_m_per_s"] if lv["best"] else float("nan")
            ref = shipped[design].speed_m_per_s
            print(
                f"  {design:<13} {100 * speed:7.3f} cm/s, library {100 * ref:7.3f} cm/s: ratio {speed / ref:.4f} "
                f"(target >= 0.99)"
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
