"""Running a generation: jobs in parallel (joblib or Dask), parts packed into shards, resumable.

Crash safety (docs/generate.md, "Resuming"):

1. Each job writes its finished sequence to a *part* file ``_parts/<split>/<id>.part`` (a plain
   binary file, ``shards.write_part``; temp file, then rename). A finished job is never lost, whenever the run dies.
2. Per split, parts are packed into shards in *plan order*: once the finished prefix of the
   split's job list fills a shard (``shard_size_mb``), it is sealed (temp file, then rename), then
   the manifest naming it is rewritten (temp, rename), then its parts are deleted. The manifest is
   the commit point; packing in plan order makes the shard boundaries independent of which
   worker finished first.
3. On start, leftovers are cleaned up: temp files are deleted, shards the manifest does not name
   are deleted (their parts still exist), parts the manifest already names are deleted, and so
   are damaged parts (truncated, or not matching their content checksum, after a machine crash;
   their jobs run again). Jobs that
   are in the manifest or have a part are skipped.
"""
from __future__ import annotations

import os
import resource
import sys
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from ..errors import InputError, MaggenError
from .config import GenerateConfig
from .jobs import Job, plan_jobs
from .manifest import CONFIG_NAME, MANIFEST_NAME, Manifest
from .pipeline import MotionFailure, StageTimer, run_job
from .record import SCHEMA_VERSION
from .synthetic import synthetic_job
from .shards import (PART_SUFFIX, Compression, OutputError, _release_scratch, part_is_complete, publish_shard,
                     read_part, record_checksum, write_part, write_shard)

PARTS_DIR = "_parts"


@dataclass
class JobResult:
    """What a worker sends back (small: the record itself stays in the part file)."""

    seq_id: str
    split: str
    frames: int = 0
    part_bytes: int = 0
    seconds: float = 0.0
    stages: dict = field(default_factory=dict)
    failure: tuple[str, str] | None = None   # (source, reason): motion skipped
    fatal: str | None = None                 # output cannot be written: abort the run
    peak_mb: float = 0.0                     # peak RSS of the worker process so far, MB
    entry: dict | None = None                # the sequence's manifest entry (without "shard")


@dataclass
class Summary:
    """Outcome of :func:`generate`.

    sequences/frames/hours: totals in the dataset after the run. new_sequences/new_frames: made by
    this run. resumed: jobs skipped because a previous run finished them. failures: ``[(source,
    reason)]``. wall_s: wall time, s. frames_per_s: new frames / wall time. peak_memory_mb: the
    largest peak RSS (``resource.getrusage``, MB) of this process, its reaped children and each
    worker process (reported by the workers with their results).
    stage_seconds: summed wall time per pipeline stage over this run's jobs, s (``checksum``: the
    content checksum; ``write``: the part file; ``pack``: sealing shards + manifest, in the parent).
    """

    out: str
    sequences: int = 0
    frames: int = 0
    hours: float = 0.0
    new_sequences: int = 0
    new_frames: int = 0
    resumed: int = 0
    shards: int = 0
    failures: list = field(default_factory=list)
    wall_s: float = 0.0
    frames_per_s: float = 0.0
    peak_memory_mb: float = 0.0
    stage_seconds: dict = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        return not self.failures

    def to_dict(self) -> dict:
        d = dict(self.__dict__)
        d["failures"] = [{"source": s, "reason": r} for s, r in self.failures]
        d["ok"] = self.ok
        return d

    def text(self) -> str:
        lines = [
            f"maggen generate: {self.out}",
            f"  sequences {self.sequences} ({self.new_sequences} new, {self.resumed} resumed), "
            f"shards {self.shards}",
            f"  frames {self.frames:,} ({self.hours:.3f} h of motion)",
            f"  wall time {self.wall_s:.1f} s, {self.frames_per_s:,.0f} frames/s, "
            f"peak memory {self.peak_memory_mb:.0f} MB",
        ]
        if self.failures:
            lines.append(f"  FAILED {len(self.failures)}:")
            lines += [f"    {s}: {r}" for s, r in self.failures]
        return "\n".join(lines)


def peak_memory_mb() -> float:
    """Peak resident memory of this process and its reaped children, MB (Linux: ru_maxrss in KiB)."""
    scale = 1.0 / 1024.0 if sys.platform != "darwin" else 1.0 / 2**20
    own = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    kids = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    return max(own, kids) * scale


def compression_of(cfg: GenerateConfig) -> Compression:
    return Compression(cfg.compression, int(cfg.compression_level), bool(cfg.shuffle), int(cfg.chunk_frames),
                       cfg.compress_keys)


def part_path(out: Path, job: Job) -> Path:
    return out / PARTS_DIR / job.split / f"{job.seq_id}{PART_SUFFIX}"


def manifest_entry(a: dict) -> dict:
    """A sequence's manifest entry (docs/format.md) from its attributes, ``shard`` not yet set."""
    return {"split": a["split"], "frames": int(a["frames"]), "motion_id": a["motion_id"],
            "motion_source": a["motion_source"], "motion_checksum": a["motion_checksum"],
            "preset": a["preset"], "scene_variant": int(a["scene_variant"]),
            "scene_seed": int(a["scene_seed"]), "variants": list(a["variants"]), "checksum": a["checksum"]}


def work(job: Job, cfg: GenerateConfig, out: str) -> JobResult:
    """Run one job and write its part file. Runs in a worker (module-level: picklable)."""
    t0 = time.perf_counter()
    timer = StageTimer()
    res = JobResult(job.seq_id, job.split)
    try:
        if cfg.pipeline == "full":
            warm_up()
            t0 = time.perf_counter()  # the first job's warm-up is not its time
        rec, attrs = (synthetic_job if cfg.pipeline == "synthetic" else run_job)(job, cfg, timer)
        with timer("checksum"):
            attrs["checksum"] = record_checksum(rec)
        p = part_path(Path(out), job)
        p.parent.mkdir(parents=True, exist_ok=True)
        with timer("write"):
            res.part_bytes = write_part(p, job.seq_id, rec, attrs, job.split)
        res.frames = int(rec["t"].shape[0])
        res.entry = manifest_entry(attrs)
    except MotionFailure as e:
        res.failure = (e.source, e.reason)
    except OutputError as e:
        res.fatal = str(e)
    except OSError as e:  # e.g. the part folder cannot be created
        res.fatal = f"{out}: cannot write output ({e.strerror or e})"
    except InputError as e:
        res.failure = (job.motion_source, str(e))
    except Exception as e:  # a bug or numerical failure in a stage: report, keep the run going
        tb = traceback.extract_tb(e.__traceback__)[-1]
        res.failure = (job.seq_id, f"{type(e).__name__}: {e} (at {Path(tb.filename).name}:{tb.lineno})")
    res.seconds = time.perf_counter() - t0
    res.stages = dict(timer.seconds)
    res.peak_mb = peak_memory_mb()
    return res


def warm_up() -> None:
    """Load the stages' compiled kernels and magpylib once per process (about a second in a fresh
    worker), outside any job's timing; cheap after the first call."""
    from ..imu import warm_up as imu_warm_up
    from ..scene import warm_up as scene_warm_up

    scene_warm_up()
    imu_warm_up()


def work_many(jobs: list[Job], cfg: GenerateConfig, out: str) -> list[JobResult]:
    """Run the jobs of one motion back to back in one worker (the motion is loaded and resampled
    once, see ``pipeline._prepared_motion``)."""
    return [work(j, cfg, out) for j in jobs]


def _by_motion(todo: list[Job]) -> list[list[Job]]:
    groups: dict[str, list[Job]] = {}
    for j in todo:
        groups.setdefault(j.motion_source, []).append(j)
    return list(groups.values())


# --- output folder housekeeping -----------------------------------------------------------------

def _prepare_out(cfg: GenerateConfig) -> Path:
    out = Path(cfg.out)
    try:
        out.mkdir(parents=True, exist_ok=True)
        probe = out / f".write-probe-{os.getpid()}"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as e:
        raise OutputError(f"{out}: output folder is not writable ({e.strerror or e})") from None
    cfg_path = out / CONFIG_NAME
    if cfg_path.exists():
        old = yaml.safe_load(cfg_path.read_text()) or {}
        try:
            old_cfg = GenerateConfig.from_dict(old, str(cfg_path))
        except InputError:
            old_cfg = None
        if old_cfg is None or old_cfg.content_dict() != cfg.content_dict():
            diff = sorted(k for k, v in cfg.content_dict().items()
                          if old_cfg is None or old_cfg.content_dict().get(k) != v)
            raise InputError(f"output folder holds a dataset made with other settings "
                             f"({', '.join(diff)} differ); use another --out", str(out))
    tmp = cfg_path.with_name(f".{CONFIG_NAME}.tmp-{os.getpid()}")
    try:
        tmp.write_text("# maggen generate: resolved configuration of this dataset\n"
                       + yaml.safe_dump(cfg.to_dict(), sort_keys=False))
        os.replace(tmp, cfg_path)
    except OSError as e:
        tmp.unlink(missing_ok=True)
        raise OutputError(f"{cfg_path}: cannot write output ({e.strerror or e})") from None
    return out


class _FolderLock:
    """Exclusive advisory lock on ``<out>/.lock`` for the duration of a run (POSIX flock): a second
    ``generate`` into the same folder is refused instead of deleting the first one's temp files."""

    def __init__(self, out: Path):
        self.path = out / ".lock"
        self.f = None

    def __enter__(self):
        try:
            import fcntl
        except ImportError:  # pragma: no cover - not POSIX
            return self
        self.f = open(self.path, "a+")
        try:
            fcntl.flock(self.f.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            self.f.close()
            self.f = None
            raise InputError("another 'maggen generate' is writing to this folder", str(self.path.parent)) from None
        return self

    def __exit__(self, *exc):
        if self.f is not None:
            self.f.close()


def _recover(out: Path, manifest: Manifest) -> None:
    """Remove what a killed run may have left: temp files, unlisted shards, committed parts."""
    for p in out.rglob(".*.tmp-*"):
        p.unlink(missing_ok=True)
    listed = {(out / s).resolve() for s in manifest.shards}
    for p in out.glob("*/shard-*.h5"):
        if p.resolve() not in listed:
            p.unlink()
    for p in (out / PARTS_DIR).glob(f"*/*{PART_SUFFIX}"):
        if p.stem in manifest.sequences or not _part_is_intact(p):  # damaged: the job reruns
            p.unlink()
    for p in (out / PARTS_DIR).glob("*/*.h5"):  # schema 2.0 parts (one-sequence HDF5): rerun
        p.unlink()


def _part_is_intact(path: Path) -> bool:
    """A part left by an earlier run is whole and its arrays match its content checksum (parts are
    not fsynced: after a machine crash a part can be truncated, or hold stale blocks)."""
    if not part_is_complete(path):
        return False
    try:
        part = read_part(path)
    except (InputError, OSError):
        return False
    return record_checksum(part.record) == part.attrs.get("checksum")


class _Packer:
    """Seals parts into shards per split, in plan order (see the module docstring).

    Writing a shard (HDF5, CPU) happens in the caller's thread; committing it — hash, fsync,
    rename, manifest, deleting its parts — in one background thread, in order, so the wait for
    the disk overlaps the next jobs. :meth:`close` waits for the last commit; a failed commit is
    raised by the next :meth:`pump` or by :meth:`close`.
    """

    def __init__(self, out: Path, jobs: list[Job], manifest: Manifest, limit_bytes: float,
                 compression: Compression):
        from concurrent.futures import ThreadPoolExecutor

        self.out, self.manifest, self.limit, self.compression = out, manifest, limit_bytes, compression
        self.queues: dict[str, list[Job]] = {}
        for j in jobs:
            if j.seq_id not in manifest.sequences:
                self.queues.setdefault(j.split, []).append(j)
        self.size: dict[str, int] = {}      # seq_id -> part bytes (finished, not sealed)
        self.entries: dict[str, dict] = {}  # seq_id -> manifest entry sent by the worker
        self.failed: set[str] = set()
        self.next_number: dict[str, int] = {}
        for rel, e in manifest.shards.items():
            n = int(Path(rel).stem.split("-")[1]) + 1
            self.next_number[e["split"]] = max(self.next_number.get(e["split"], 0), n)
        self.committer = ThreadPoolExecutor(max_workers=1, thread_name_prefix="maggen-commit")
        self.pending: list = []
        self.failed_commit = False  # set by the commit thread: later commits are dropped

    def add(self, res: JobResult) -> None:
        if res.failure or res.fatal:
            self.failed.add(res.seq_id)
        else:
            self.size[res.seq_id] = res.part_bytes
            if res.entry is not None:
                self.entries[res.seq_id] = res.entry

    def pump(self, final: bool = False) -> None:
        self._check_commits()
        for split in list(self.queues):
            self._pump_split(split, final)

    def close(self, wait: bool = True) -> None:
        """Wait for the outstanding commits (``wait``) and raise the first failure."""
        self.committer.shutdown(wait=wait)
        _release_scratch()
        if wait:
            self._check_commits()

    def _check_commits(self, keep: int | None = None) -> None:
        """Raise the first failed commit; with ``keep``, first wait until at most ``keep`` are
        outstanding (back-pressure: a slow disk must not pile up shards written but not committed)."""
        if keep is not None:
            while len([f for f in self.pending if not f.done()]) > keep:
                self.pending[0].exception()  # waits for the oldest
                self._check_commits()
        still = []
        for fut in self.pending:
            if fut.done():
                fut.result()  # raises the commit's error in the caller's thread
            else:
                still.append(fut)
        self.pending = still

    def _pump_split(self, split: str, final: bool) -> None:
        q = self.queues[split]
        while q:
            group, total, closed = [], 0, False
            for j in q:
                if j.seq_id in self.failed:
                    group.append(j)
                    continue
                if j.seq_id not in self.size:
                    break
                b = self.size[j.seq_id]
                if total and total + b > self.limit:
                    closed = True
                    break
                group.append(j)
                total += b
            else:
                closed = final
            if not closed or not group:
                return
            ok = [j for j in group if j.seq_id not in self.failed]
            if ok:
                self._seal(split, ok)
            del q[:len(group)]

    def _seal(self, split: str, jobs: list[Job]) -> None:
        number = self.next_number.get(split, 0)
        self.next_number[split] = number + 1
        rel = f"{split}/shard-{number:05d}.h5"
        path = self.out / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        parts = [part_path(self.out, j) for j in jobs]
        tmp, done = write_shard(parts, path, split, self.compression)
        # parts of an earlier, killed run have no entry from a worker: their attributes say it
        entries = {sid: {"shard": rel, **(self.entries.pop(sid, None) or manifest_entry(a))} for sid, a in done}
        for j in jobs:
            self.size.pop(j.seq_id, None)
        self.pending.append(self.committer.submit(self._commit, split, rel, tmp, path, entries, parts))
        self._check_commits(keep=2)

    def _commit(self, split: str, rel: str, tmp: Path, path: Path, entries: dict, parts: list[Path]) -> None:
        # the order is the crash-safety argument: shard renamed, then the manifest names it, then
        # its parts go. After a failed commit the later ones are dropped (their parts stay), so a
        # resume packs the same shards in the same order as an uninterrupted run.
        if self.failed_commit:
            tmp.unlink(missing_ok=True)
            return
        try:
            checksum = publish_shard(tmp, path, with_checksum=True)
        except BaseException:
            self.failed_commit = True
            raise
        self.manifest.shards[rel] = {"split": split, "checksum": checksum,
                                     "bytes": path.stat().st_size, "sequences": list(entries)}
        self.manifest.sequences.update(entries)
        self.manifest.save(self.out)
        for p in parts:
            p.unlink(missing_ok=True)


# --- execution backends -------------------------------------------------------------------------

def _run_joblib(todo: list[Job], cfg: GenerateConfig, out: Path):
    from joblib import Parallel, delayed

    if int(cfg.jobs) == 1:
        for j in todo:
            yield work(j, cfg, str(out))
        return
    par = Parallel(n_jobs=int(cfg.jobs), backend="loky", return_as="generator_unordered")
    for results in par(delayed(work_many)(g, cfg, str(out)) for g in _by_motion(todo)):
        yield from results


def _run_dask(todo: list[Job], cfg: GenerateConfig, out: Path):
    try:
        from distributed import Client, as_completed
    except ImportError:
        raise InputError("--dask needs the 'distributed' package (pip install 'maggen[dask]')") from None
    own = isinstance(cfg.dask, str)
    client = Client(cfg.dask) if own else cfg.dask
    local_cfg = cfg.replace(dask=None)
    try:
        groups = _by_motion(todo)
        futures = client.map(work_many, groups, cfg=local_cfg, out=str(out), pure=False,
                             key=[f"maggen-generate-{g[0].seq_id}-{os.getpid()}-{time.time_ns()}" for g in groups])
        try:
            for fut in as_completed(futures):
                yield from fut.result()
        finally:
            client.cancel(futures)
    finally:
        if own:
            client.close()


def generate(config: GenerateConfig | dict | str | Path) -> Summary:
    """Generate (or resume) a dataset; return its :class:`Summary`.

    config: a :class:`GenerateConfig`, a mapping of its fields, or a YAML file.
    Raises :class:`InputError` on bad settings, :class:`OutputError` if the output cannot be
    written (no partial shard is left). Failed motions do not raise: see ``Summary.failures``.
    """
    t0 = time.perf_counter()
    if isinstance(config, (str, Path)):
        cfg = GenerateConfig.load(config)
    elif isinstance(config, dict):
        cfg = GenerateConfig.from_dict(config)
    else:
        cfg = config
    if cfg.pipeline == "full":
        from ..scene import load_preset

        for preset in cfg.scenes:  # a bad preset is a settings error, not one failure per job
            load_preset(preset)
    out = _prepare_out(cfg)
    with _FolderLock(out):
        return _generate(cfg, out, t0)


def _generate(cfg: GenerateConfig, out: Path, t0: float) -> Summary:
    jobs = plan_jobs(cfg)
    # A missing manifest is a fresh folder; an unreadable one is an error (never "recover" shards
    # away because the manifest could not be parsed).
    if (out / MANIFEST_NAME).exists():
        manifest = Manifest.load(out)
        if str(manifest.schema_version).split(".")[0] != SCHEMA_VERSION.split(".")[0]:
            raise InputError(f"output folder holds a dataset of schema {manifest.schema_version} (this "
                             f"writer: {SCHEMA_VERSION}); use another --out", str(out))
    else:
        manifest = Manifest(config_sha256=cfg.fingerprint(), rate=float(cfg.rate))
    _recover(out, manifest)
    # part sizes are the uncompressed arrays: a shard of several sequences stays near or under
    # shard_size_mb (a single longer sequence gets a shard of its own)
    packer = _Packer(out, jobs, manifest, float(cfg.shard_size_mb) * 1e6, compression_of(cfg))
    todo, resumed = [], 0
    for j in jobs:
        if j.seq_id in manifest.sequences:
            resumed += 1
        elif part_path(out, j).exists():
            resumed += 1
            packer.size[j.seq_id] = part_path(out, j).stat().st_size
        else:
            todo.append(j)
    summary = Summary(out=str(out), resumed=resumed)
    failures: dict[tuple[str, str], None] = {}
    worker_peak = 0.0
    backend = _run_dask if cfg.dask is not None else _run_joblib
    from tqdm.auto import tqdm

    bar = tqdm(total=len(jobs), initial=resumed, unit="seq", disable=not cfg.progress,
               desc="generate", dynamic_ncols=True, file=sys.stderr)
    try:
        packer.pump()
        for res in backend(todo, cfg, out):
            if res.fatal:
                raise OutputError(res.fatal)
            if res.failure:
                failures[res.failure] = None
            else:
                summary.new_sequences += 1
                summary.new_frames += res.frames
            for k, v in res.stages.items():
                summary.stage_seconds[k] = summary.stage_seconds.get(k, 0.0) + v
            packer.add(res)
            tp = time.perf_counter()
            packer.pump()
            summary.stage_seconds["pack"] = summary.stage_seconds.get("pack", 0.0) + time.perf_counter() - tp
            worker_peak = max(worker_peak, res.peak_mb)
            bar.update(1)
            el = time.perf_counter() - t0
            bar.set_postfix_str(f"{summary.new_frames / max(el, 1e-9):,.0f} frames/s, {len(failures)} failed")
        tp = time.perf_counter()
        packer.pump(final=True)
        tc = time.perf_counter()
        packer.close()
        summary.stage_seconds["pack"] = summary.stage_seconds.get("pack", 0.0) + tc - tp
        # the last shard's hash and fsync: the one commit that no job overlaps
        summary.stage_seconds["commit"] = time.perf_counter() - tc
    except (MaggenError, KeyboardInterrupt):
        raise
    except Exception as e:  # a worker process died, the Dask cluster went away, ...
        raise MaggenError(f"{out}: generation stopped ({type(e).__name__}: {e}); finished sequences "
                          f"are kept, rerun the same command to resume") from e
    finally:
        bar.close()
        # let a commit in flight finish (it is consistent on its own); its error, if any, was
        # raised above or is superseded by the one propagating
        packer.committer.shutdown(wait=True)
    manifest.failures = [{"source": s, "reason": r} for s, r in failures]
    manifest.save(out)
    summary.failures = list(failures)
    summary.sequences = len(manifest.sequences)
    summary.frames = sum(int(e["frames"]) for e in manifest.sequences.values())
    summary.hours = summary.frames / float(cfg.rate) / 3600.0
    summary.shards = len(manifest.shards)
    summary.wall_s = time.perf_counter() - t0
    summary.frames_per_s = summary.new_frames / max(summary.wall_s, 1e-9)
    summary.peak_memory_mb = max(peak_memory_mb(), worker_peak)
    return summary
