"""``maggen bench corrector``: YawCorrector training / streaming / batched inference frames per second."""
from __future__ import annotations

from ._common import print_json


def register(subparsers) -> None:
    p = subparsers.add_parser("corrector", help="YawCorrector speed: training, streaming (1 core), batched",
                              description="Training frames/s, streaming frames/s (batch 1, one CPU core, "
                                          "numpy engine; torch nn.LSTM and the paper's 400 frames/s as peers) "
                                          "and batched inference frames/s.")
    p.add_argument("--hidden", type=int, default=256)
    p.add_argument("--layers", type=int, default=2)
    p.add_argument("--quick", action="store_true", help="fewer frames and steps (noisier)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def run(args) -> int:
    from maggen.bench.corrector import bench_corrector

    res = bench_corrector(args.hidden, args.layers, quick=args.quick)
    if args.json:
        print_json(res)
        return 0
    s, t, b = res["streaming_one_core"], res["training"], res["batched_inference"]
    print(f"streaming, batch 1, one core: corrector {s['streaming_corrector_fps']:,.0f} frames/s "
          f"(with the 5–10° gate {s['streaming_corrector_gated_fps']:,.0f}; network alone "
          f"{s['numpy_engine_fps']:,.0f}, as numpy calls {s['numpy_ops_engine_fps']:,.0f}; "
          f"torch nn.LSTM {s['torch_lstm_step_fps']:,.0f}; "
          f"paper {res['peers']['paper_yawcorrector_fps_gpu']:.0f} on GPU) — target 4,000: "
          f"{'PASS' if res['targets']['streaming_pass'] else 'FAIL'}")
    print(f"training: {t['train_fps']:,.0f} frames/s (batch {t['train_batch']} × {t['train_seq_len']}, "
          f"{t['train_threads']} threads)")
    print(f"batched inference: {b['batched_fps']:,.0f} frames/s ({b['batched_sequences']} × {b['batched_frames']})")
    print(f"(load average {res['load_average']}: figures are noisy on a shared machine)")
    return 0
