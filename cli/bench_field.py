"""``maggen bench field``: our field engine vs magpylib getB on a 20-object office scene."""
from __future__ import annotations

from ._common import print_json


def register(subparsers) -> None:
    p = subparsers.add_parser("field", help="field engine vs magpylib: throughput and max relative error")
    p.add_argument("--points", type=int, default=60_000, help="number of points (default 60000)")
    p.add_argument("--objects", type=int, default=20, help="object sources in the scene (default 20)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--repeat", type=int, default=3, help="timing repeats for our engine (best is kept)")
    p.add_argument("--job", action="store_true",
                   help="instead: µs per frame of the scene, field and IMU stages of generation jobs "
                        "(procedural motions in office scenes)")
    p.add_argument("--motions", type=int, default=8, help="motions for --job (default 8)")
    p.add_argument("--float32-dipoles", action="store_true",
                   help="with --job: FieldEngine(dipole_precision='float32')")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def run(args) -> int:
    from maggen.bench.field import run as bench

    if args.job:
        return _run_job(args)
    r = bench(args.points, args.objects, args.seed, args.repeat)
    if args.json:
        print_json(r)
        return 0
    for label in ("with_floor_grid", "objects_only"):
        x = r[label]
        print(f"{label}: {x['objects']} objects, {x['elementary_sources']} elementary sources, {x['points']} points")
        print(f"  ours      {x['ours_s'] * 1e3:8.1f} ms  {x['ours_point_sources_per_s'] / 1e6:8.1f} M point*source/s"
              f"  (engine build {x['engine_build_s'] * 1e3:.2f} ms)")
        print(f"  magpylib  {x['magpylib_s'] * 1e3:8.1f} ms  {x['magpylib_point_sources_per_s'] / 1e6:8.1f} M point*source/s")
        print(f"  ratio {x['ratio']:.1f}x   max rel error {x['max_rel_error']:.2e}   "
              f"near-zone evaluations {x['near_zone_evaluations']}")
    return 0


def _run_job(args) -> int:
    from maggen.bench.field import bench_job_stages
    from maggen.errors import InputError

    if args.motions < 1 or args.repeat < 1:
        raise InputError("--motions and --repeat must be >= 1", "bench field")
    r = bench_job_stages(args.motions, args.seed, repeat=args.repeat,
                         dipole_precision="float32" if args.float32_dipoles else "float64")
    if args.json:
        print_json(r)
        return 0
    print(f"generation job stages, {r['motions']} motions in {r['preset']} scenes, {r['frames']} frames x 6 IMUs, "
          f"{r['dipole_precision']} dipoles")
    for k, v in r["us_per_frame"].items():
        print(f"  {k:12s} {v:6.2f} us/frame")
    print(f"  {'total':12s} {r['total_us_per_frame']:6.2f} us/frame (target {r['target_us_per_frame']:g})"
          f"   warm-up once per process {r['warm_up_s']:.2f} s")
    return 0
