"""``maggen bench fusion``: our compiled ESKF vs VQF's C++ filter, IMU samples per second per core."""
from __future__ import annotations

from ._common import print_json


def register(subparsers) -> None:
    p = subparsers.add_parser("fusion", help="ESKF vs VQF: IMU samples/s per core and accuracy, side by side",
                              description="Times maggen's compiled ESKF (kernel alone and fuse_many end to end) "
                                          "and VQF's updateBatch on the same synthetic noisy rotating IMUs, and "
                                          "the generator's fusion + labels per frame (k1 and k3, fused vs "
                                          "per-variant path).")
    p.add_argument("--samples", type=int, default=100_000, help="samples per IMU (default 100000)")
    p.add_argument("--imus", type=int, default=6, help="number of IMUs (default 6)")
    p.add_argument("--repeat", type=int, default=3, help="timing repeats, best kept (default 3)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--offline", action="store_true", help="also time vqf.offlineVQF")
    p.add_argument("--gen-sequences", type=int, default=16,
                   help="office sequences (procedural motions) of the generator's fusion + labels timing, "
                        "0 to skip it (default 16)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def run(args) -> int:
    from maggen.bench.fusion import run as bench
    from maggen.errors import InputError

    if args.samples < 100 or args.imus < 1 or args.repeat < 1:
        raise InputError("--samples must be >= 100, --imus and --repeat >= 1")
    if args.gen_sequences < 0:
        raise InputError("--gen-sequences must be >= 0")
    r = bench(args.samples, args.imus, args.repeat, args.seed, args.offline, args.gen_sequences)
    if args.json:
        print_json(r)
        return 0
    w = r["workload"]
    print(f"{w['imus']} IMUs x {w['samples_per_imu']} samples at {w['rate_hz']:g} Hz, one core")
    for k, v in r["samples_per_s"].items():
        print(f"  {k:18s} {v / 1e6:6.2f} M samples/s")
    print(f"  ratio vs VQF: kernel {r['ratio_vs_vqf']['eskf_kernel']:.2f}x, end to end {r['ratio_vs_vqf']['eskf_fuse']:.2f}x"
          f"  -> target {'met' if r['target_met'] else 'NOT met'}")
    print(f"  mean error: eskf {r['mean_error_deg']['eskf']:.2f} deg, vqf {r['mean_error_deg']['vqf']:.2f} deg")
    g = r.get("generation")
    if g:
        u = g["us_per_frame"]
        print(f"generator's fusion + labels (k1 + k3), {g['sequences']} office sequences, {g['frames']} frames:")
        print(f"  fused {u['fused']:.2f} us/frame, per-variant {u['per_variant']:.2f} us/frame ({g['speedup']:.1f}x)"
              f"  -> target {'met' if g['target_met'] else 'NOT met'}")
        print(f"  largest difference of any stored array: {max(g['max_abs_diff'].values()):.2g}")
    print(f"  (load average {r['load_average']}: figures are noisy on a shared machine)")
    return 0
