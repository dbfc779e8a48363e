"""Speed of video capture: the pose pass and the whole video -> Motion path, on the sports2d demo video.

Prints, measured in one run (the demo: 1768 x 994, 30 fps, 230 frames, 7.7 s; needs the video
extra and ``pip install --no-deps sports2d==0.8.34``):

* decoding alone (OpenCV), frames/s: the floor under everything else;
* the pose pass (decode + MediaPipe Pose, full model, tracking mode), frames/s and times real time;
* the whole path ``map_capture`` (pose pass, joints, filter, 50 Hz, mapping) uncached, frames/s;
* the same with the pose pass cached (the second ``map`` of a video), and the speed-up;
* the share of frames with a person, and the other processes' load during each timing.

``--frames N`` limits the pass to the first N frames (default: all).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from importlib.metadata import PackageNotFoundError, files
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from bench._common import timed  # noqa: E402


def _demo() -> Path:
    try:
        found = [f for f in files("sports2d") or [] if f.name == "demo.mp4"]
    except PackageNotFoundError:
        found = []
    if not found:
        sys.exit("bench/video.py: the demo video is missing: pip install --no-deps sports2d==0.8.34")
    return Path(str(found[0].locate()))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=None, help="first N frames only")
    args = parser.parse_args()
    try:
        import cv2
    except ImportError:
        sys.exit("bench/video.py: needs the video extra: pip install -e '.[video]'")
    from nao_workbench.mapping import legs
    from nao_workbench.mapping.retarget import map_capture
    from nao_workbench.mapping.video import PoseSettings, pose_track

    video = _demo()
    settings = PoseSettings(max_frames=args.frames)
    legs.leg_tables()  # the mapping's lookup table, built once per process (0.2 s), not a video cost

    def decode() -> int:
        capture, n = cv2.VideoCapture(str(video)), 0
        while (args.frames is None or n < args.frames) and capture.read()[0]:
            n += 1
        capture.release()
        return n

    frames = decode()
    wall, load = timed(decode, repeats=2)
    print(f"video: {video.name}, {frames} frames at 30 fps = {frames / 30:.1f} s")
    print(f"decode only (OpenCV):              {frames / wall:7.1f} frames/s   (other load {load:.2f} cores)")

    with tempfile.TemporaryDirectory() as cache:
        holder: dict = {}

        def pose_pass() -> None:
            holder["track"] = pose_track(video, settings, use_cache=False, progress=False)

        wall, load = timed(pose_pass, repeats=1)
        track = holder["track"]
        rate = track.num_frames / wall
        print(
            f"pose pass (decode + MediaPipe):    {rate:7.1f} frames/s = {rate / 30:.2f}x real time at 30 fps"
            f"   (person in {track.meta['frames_with_person']} of {track.num_frames} frames"
            f" = {100 * track.meta['person_share']:.1f} %; other load {load:.2f} cores)"
        )
        if args.frames is not None:
            print("(--frames: the whole-path timings below use the whole video)")
            return

        import os

        os.environ["NAO_WORKBENCH_CACHE_DIR"] = cache

        def whole() -> None:
            holder["motion"] = map_capture(video)

        t0 = time.perf_counter()
        whole()  # uncached: fills the cache
        cold = time.perf_counter() - t0
        motion = holder["motion"]
        warm, load = timed(whole, repeats=3)
        print(
            f"video -> Motion, uncached:         {frames / cold:7.1f} frames/s   ({cold:.1f} s for"
            f" {motion.num_frames} motion frames at 50 Hz)"
        )
        print(
            f"video -> Motion, pose pass cached: {frames / warm:7.1f} frames/s   ({warm * 1e3:.0f} ms;"
            f" {cold / warm:.0f}x faster; other load {load:.2f} cores)"
        )


if __name__ == "__main__":
    main()
