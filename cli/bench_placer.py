"""``maggen bench placer``: IMU placer frames per second (one core) against a plain-numpy peer."""
from __future__ import annotations

from ._common import print_json


def register(subparsers) -> None:
    p = subparsers.add_parser("placer", help="IMU placer frames/s (one core) vs a plain-numpy peer")
    p.add_argument("--frames", type=int, default=20_000, help="frames per timed call (default 20000)")
    p.add_argument("--repeat", type=int, default=5, help="timing repeats (best is kept)")
    p.add_argument("--body", default="open", help="'open' or an SMPL model file")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def run(args) -> int:
    from maggen.bench.placer import run as bench
    from maggen.errors import InputError

    if args.frames < 10 or args.repeat < 1:
        raise InputError("--frames must be >= 10 and --repeat >= 1", "bench placer")
    r = bench(args.frames, args.repeat, args.body, args.seed)
    if args.json:
        print_json(r)
        return 0
    print(f"placer on the {r['body']} body, {r['frames']} frames, one thread")
    print(f"  ours                 {r['frames_per_s']:12,.0f} frames/s   (target {r['target_frames_per_s']:,})")
    print(f"  ours + mounting      {r['frames_per_s_with_mounting']:12,.0f} frames/s")
    print(f"  generator's call     {r['frames_per_s_generator_call']:12,.0f} frames/s   "
          "(mounting, root_rot, joint_rot=False)")
    print(f"  numpy peer           {r['numpy_peer_frames_per_s']:12,.0f} frames/s   "
          f"speed-up {r['speedup_vs_numpy']:.1f}x, max |diff| {r['max_abs_diff_vs_numpy']:.1e}")
    return 0
