"""``maggen bench corrector``: YawCorrector training, streaming and batched inference speed.

Streaming is measured in a child process restricted to one CPU core (affinity), with one BLAS and
one torch thread, at batch 1 — the setting of a live motion-capture loop. Peers side by side: torch
``nn.LSTM`` stepped frame by frame, and the paper's 400 frames/s (i9-13900KF + RTX 4090).
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
import time

import numpy as np
from ._timing import best_of

PAPER_FPS = 400.0


def _model(hidden: int, layers: int, seed: int = 0):
    import torch

    from ..corrector import CorrectorConfig, YawCorrector

    torch.manual_seed(seed)
    m = YawCorrector(CorrectorConfig(hidden=hidden, lstm_layers=layers))
    r = np.random.default_rng(seed)
    m.set_normalization(r.normal(0, 0.3, 63), r.uniform(0.5, 2.0, 63))
    return m.eval()


def stream_rates(hidden: int = 256, layers: int = 2, frames: int = 2000, repeats: int = 3) -> dict:
    """Frames/s at batch 1 in *this* process.

    ``numpy_engine_fps``: the network alone (:class:`NumpyCorrectorEngine`, compiled step);
    ``numpy_ops_engine_fps``: the same network as numpy calls (the engine's previous path);
    ``streaming_corrector_fps`` / ``_gated_fps``: the full :class:`StreamingCorrector` step
    (features, network, weight, rotation) with the paper's rule / the 5–10° magnitude gate;
    ``torch_lstm_step_fps``: torch ``nn.LSTM`` stepped frame by frame.
    """
    import torch

    from ..corrector import NumpyCorrectorEngine, StreamingCorrector, WeightingConfig, synthetic_record
    from ..corrector.engine import torch_reference

    m = _model(hidden, layers)
    rec = synthetic_record(T=frames, seed=1, variants=("k3",))
    x = rec["k3/inputs"]
    eng = NumpyCorrectorEngine(m)
    for xi in x[:50]:
        eng.step_raw(xi)

    def run_engine():
        for xi in x:
            eng.step_raw(xi)

    def run_engine_numpy():
        for xi in x:
            eng.step_raw_numpy(xi)

    sc = StreamingCorrector(m)
    sg = StreamingCorrector(m, WeightingConfig.recommended())
    R, a, g, f = rec["k3/R_err"], rec["k3/acc_G"], rec["k3/gyr_G"], rec["k3/flags"]

    def run_full():
        for i in range(frames):
            sc.step(R[i], a[i], g[i], f[i])

    def run_gated():
        for i in range(frames):
            sg.step(R[i], a[i], g[i], f[i])

    xt = torch.as_tensor(x)[:, None, None, :]

    def run_torch():
        st = None
        with torch.inference_mode():
            for i in range(min(frames, 1000)):
                _, st = m(xt[i], st)

    eng.reset()
    diff = float(np.abs(eng.run(x[:300]) - torch_reference(m, x[:300])).max())
    return {
        "numpy_engine_fps": frames / best_of(run_engine, repeats)[0],
        "numpy_ops_engine_fps": frames / best_of(run_engine_numpy, repeats)[0],
        "streaming_corrector_fps": frames / best_of(run_full, repeats)[0],
        "streaming_corrector_gated_fps": frames / best_of(run_gated, repeats)[0],
        "torch_lstm_step_fps": min(frames, 1000) / best_of(run_torch, repeats)[0],
        "numpy_vs_torch_max_abs_diff_rad": diff,
        "torch_threads": torch.get_num_threads(),
    }


def _child_main() -> None:  # entry point of the one-core child process
    args = json.loads(sys.argv[1])
    import torch

    torch.set_num_threads(1)
    print(json.dumps(stream_rates(**args)))


def stream_rates_one_core(hidden: int = 256, layers: int = 2, frames: int = 2000, repeats: int = 3) -> dict:
    """:func:`stream_rates` in a child process pinned to one core with single-threaded BLAS/torch."""
    env = dict(os.environ, OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1", MKL_NUM_THREADS="1")
    code = "import sys; from maggen.bench.corrector import _child_main; _child_main()"
    cmd = [sys.executable, "-c", code, json.dumps(dict(hidden=hidden, layers=layers, frames=frames, repeats=repeats))]
    cpu = sorted(os.sched_getaffinity(0))[-1] if hasattr(os, "sched_getaffinity") else None

    def pin():
        if cpu is not None:
            os.sched_setaffinity(0, {cpu})

    out = subprocess.run(cmd, env=env, capture_output=True, text=True, check=True, preexec_fn=pin)
    res = json.loads(out.stdout.strip().splitlines()[-1])
    res["cpu"] = cpu
    return res


def train_rate(hidden: int = 256, layers: int = 2, batch: int = 256, seq_len: int = 200, steps: int = 3,
               threads: int = 0) -> dict:
    """Training frames/s (forward + backward + Adam step) on random windows."""
    import torch

    from ..corrector.loss import corrector_loss

    if threads:
        torch.set_num_threads(threads)
    m = _model(hidden, layers).train()
    opt = torch.optim.Adam(m.parameters(), lr=1e-3)
    g = torch.Generator().manual_seed(0)
    x = torch.randn(batch, seq_len, 63, generator=g)
    y = (torch.rand(batch, seq_len, 5, generator=g) - 0.5) * 2

    def step():
        out, _ = m(x)
        loss = corrector_loss("chord", out, y, m.config.head)
        opt.zero_grad()
        loss.backward()
        opt.step()

    step()  # warm-up
    t0 = time.perf_counter()
    for _ in range(steps):
        step()
    dt = time.perf_counter() - t0
    return {"train_fps": steps * batch * seq_len / dt, "train_batch": batch, "train_seq_len": seq_len,
            "train_threads": torch.get_num_threads()}


def batched_rate(hidden: int = 256, layers: int = 2, sequences: int = 100, frames: int = 1000,
                 threads: int = 0) -> dict:
    """Batched inference frames/s: ``predict_deltas`` over ``sequences`` × ``frames``."""
    import torch

    from ..corrector import predict_deltas

    if threads:
        torch.set_num_threads(threads)
    m = _model(hidden, layers)
    xs = list(np.random.default_rng(0).normal(size=(sequences, frames, 63)).astype(np.float32))
    predict_deltas(m, xs[:2], batch=2)
    t0 = time.perf_counter()
    predict_deltas(m, xs, batch=sequences)
    dt = time.perf_counter() - t0
    return {"batched_fps": sequences * frames / dt, "batched_sequences": sequences, "batched_frames": frames,
            "batched_threads": torch.get_num_threads()}


def bench_corrector(hidden: int = 256, layers: int = 2, quick: bool = False) -> dict:
    """All corrector speed figures (frames/s), with the targets and the peers."""
    t0 = time.time()
    stream = stream_rates_one_core(hidden, layers, frames=1000 if quick else 3000, repeats=2 if quick else 3)
    tr = train_rate(hidden, layers, batch=64 if quick else 256, steps=2 if quick else 3)
    bi = batched_rate(hidden, layers, sequences=20 if quick else 100, frames=500 if quick else 1000)
    return {
        "model": {"hidden": hidden, "lstm_layers": layers},
        "streaming_one_core": stream,
        "training": tr,
        "batched_inference": bi,
        "peers": {"paper_yawcorrector_fps_gpu": PAPER_FPS,
                  "torch_nn_lstm_batch1_fps": stream["torch_lstm_step_fps"]},
        "targets": {"streaming_fps": 4000.0, "streaming_pass": stream["streaming_corrector_fps"] >= 4000.0},
        "cpu_count": os.cpu_count(),
        "load_average": os.getloadavg() if hasattr(os, "getloadavg") else None,
        "seconds": time.time() - t0,
    }
