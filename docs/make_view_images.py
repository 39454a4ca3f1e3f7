"""Screenshots of saved recordings, headless, for the README and docs/viewing.md.

Starts a headless rerun viewer (Mesa's software Vulkan driver: ``apt-get install -y
mesa-vulkan-drivers``), opens each recording through rerun's experimental viewer client,
waits until the start-up notices are gone, optionally steps a timeline, and saves a PNG
reduced to 256 colours (Pillow, fast octree) to stay small.

    python docs/make_view_images.py OUT.png REC.rrd [--time grasp=3] [--size 1280x800]
    python docs/make_view_images.py OUT.png REC.rrd --time sim_time=2.1s   # seconds
"""

from __future__ import annotations

import argparse
import os
import pathlib
import shutil
import signal
import socket
import subprocess
import sys
import time


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def screenshot(recording: pathlib.Path, out: pathlib.Path, *, size: str = "1280x800",
               time_step: tuple[str, int | float] | None = None, wait: float = 16.0) -> None:
    """Open ``recording`` in a headless viewer and save what it shows to ``out``."""
    import rerun as rr
    from PIL import Image

    exe = shutil.which("rerun") or shutil.which("rerun", path=os.path.dirname(sys.executable))
    if exe is None:
        raise SystemExit("no rerun executable (it comes with rerun-sdk)")
    port = _free_port()
    viewer = subprocess.Popen([exe, "--headless", "--window-size", size, "--port", str(port)],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                              start_new_session=True)
    try:
        deadline = time.monotonic() + 60
        while True:
            with socket.socket() as s:
                if s.connect_ex(("127.0.0.1", port)) == 0:
                    break
            if time.monotonic() > deadline or viewer.poll() is not None:
                raise SystemExit("the headless viewer did not start")
            time.sleep(0.1)
        client = rr.experimental.ViewerClient.connect(f"rerun+http://127.0.0.1:{port}/proxy")
        client.open(str(recording.resolve()))
        time.sleep(wait)  # the start-up notices fade out
        if time_step is not None:
            name, value = time_step
            at = ({"duration": value} if isinstance(value, float)  # seconds (sim_time)
                  else {"sequence": value})
            client.set_time(name, **at, play_state="paused")
            time.sleep(3.0)
        raw = out.with_suffix(".raw.png")
        client.save_screenshot(str(raw))
        with Image.open(raw) as im:
            # fast octree keeps small distinct patches (the colour bar) that median cut merges
            im.convert("RGB").quantize(256, method=Image.Quantize.FASTOCTREE).save(
                out, optimize=True)
        raw.unlink()
    finally:
        os.killpg(viewer.pid, signal.SIGTERM)
        viewer.wait(timeout=10)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("out", type=pathlib.Path)
    parser.add_argument("recording", type=pathlib.Path)
    parser.add_argument("--time", default=None, metavar="TIMELINE=STEP",
                        help="step a sequence timeline (grasp=3) or, ending in s, a "
                             "duration timeline to that many seconds (sim_time=2.1s)")
    parser.add_argument("--size", default="1280x800")
    parser.add_argument("--wait", type=float, default=16.0)
    args = parser.parse_args()
    step = None
    if args.time:
        name, value = args.time.split("=")
        step = (name, float(value[:-1]) if value.endswith("s") else int(value))
    screenshot(args.recording, args.out, size=args.size, time_step=step, wait=args.wait)


if __name__ == "__main__":
    main()
