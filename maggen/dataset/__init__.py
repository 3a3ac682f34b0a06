"""maggen.dataset: generation jobs, HDF5 shards, manifest, readers (docs/format.md, docs/generate.md).

One job = one motion in one sampled scene -> one sequence record (:func:`run_job`);
:func:`generate` runs the jobs (joblib or Dask), packs them into shards and writes the manifest;
:class:`ShardReader` and :class:`WindowDataset` (torch, imported lazily) read them back.
"""
from .config import GenerateConfig
from .jobs import Job, plan_jobs
from .manifest import Manifest
from .naive import naive_orientations, naive_yaw_walk
from .pipeline import MotionFailure, run_job
from .placement import place_in_room, place_root_in_room, turn_roots, walkable_target
from .reader import ShardReader
from .record import BASE_KEYS, DERIVED_KEYS, KNOWN_VARIANTS, SCHEMA_VERSION, VARIANT_KEYS, check_record
from .runner import Summary, generate
from .shards import Compression, OutputError, record_checksum
from .splits import assign_splits, scene_seed, split_of
from .stats import format_inspect, inspect_dataset
from .validate import validate_dataset

__all__ = [
    "BASE_KEYS", "Compression", "DERIVED_KEYS", "GenerateConfig", "Job", "KNOWN_VARIANTS", "Manifest", "MotionFailure",
    "OutputError", "SCHEMA_VERSION", "ShardReader", "Summary", "VARIANT_KEYS", "WindowDataset",
    "assign_splits", "check_record", "format_inspect", "generate", "inspect_dataset",
    "naive_orientations", "naive_yaw_walk", "place_in_room", "place_root_in_room", "plan_jobs", "record_checksum", "walkable_target",
    "run_job", "scene_seed", "split_of", "turn_roots", "validate_dataset",
]


def __getattr__(name):
    # torch is an optional dependency: import it only when the Dataset is asked for.
    if name == "WindowDataset":
        from .windows import WindowDataset

        return WindowDataset
    raise AttributeError(f"module 'maggen.dataset' has no attribute {name!r}")
