"""CPU time of `fessim animate` on finished runs: GIF and MP4 at 25 fps, split into the replay through
OpenSim, the drawing and the encoding (ffmpeg's own CPU counted as the child process's), and a still
(PNG) of one frame of each run.

    python bench/bench_animation.py RUN_DIR [RUN_DIR ...] [--fps 25] [--still-at 0.5] [--stills DIR]

--still-at: where in each run the still is taken (a fraction of its duration). CPU times, not wall
times: the machine these were measured on is shared.
"""

from __future__ import annotations

import argparse
import resource
import time
from pathlib import Path

from fessim.reporting.animation.animate import run_scene
from fessim.reporting.animation.scene import HEIGHT_PX, WIDTH_PX
from fessim.reporting.animation.writers import frame_writer


def cpu_s() -> float:
    """CPU seconds of this process and its finished children (ffmpeg)."""
    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    return time.process_time() + children.ru_utime + children.ru_stime


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    parser.add_argument("runs", nargs="+", type=Path)
    parser.add_argument("--fps", type=float, default=25.0)
    parser.add_argument("--still-at", type=float, default=0.5)
    parser.add_argument("--stills", type=Path, default=Path("."))
    args = parser.parse_args()
    args.stills.mkdir(parents=True, exist_ok=True)
    for run in args.runs:
        for suffix in (".gif", ".mp4"):
            started = cpu_s()
            scene = run_scene(run, fps=args.fps)
            prepared = cpu_s()
            frames = len(scene.replay.time_s)
            writer = frame_writer(run / f"bench-animation{suffix}", args.fps, (WIDTH_PX, HEIGHT_PX))
            drawing_s = 0.0
            for frame in range(frames):
                before = cpu_s()
                image = scene.draw(frame)
                drawing_s += cpu_s() - before
                writer.write(image)
            writer.close()
            total_s = cpu_s() - started
            duration_s = frames / args.fps
            print(f"{run.name} {suffix}: {frames} frames ({duration_s:g} s of the run) in {total_s:.1f} s CPU: "
                  f"replay and set-up {prepared - started:.1f} s, drawing {drawing_s:.1f} s, encoding "
                  f"{total_s - (prepared - started) - drawing_s:.1f} s; "
                  f"{(run / f'bench-animation{suffix}').stat().st_size / 1e6:.1f} MB")
        still = args.stills / f"animation-{run.name}.png"
        scene.draw(min(frames - 1, int(args.still_at * frames))).save(still)
        print(f"  still: {still}")


if __name__ == "__main__":
    main()
