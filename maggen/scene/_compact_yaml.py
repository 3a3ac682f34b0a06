"""A fast, compact YAML emitter for plain data (``Scene.to_yaml(compact=True)``: the scene
attribute of every generated sequence).

PyYAML's representer is pure Python and cost more than sampling the scene; this writes the same
mapping in flow style (JSON text, which is YAML flow syntax, from the C encoder: about 100x faster
than PyYAML), and ``yaml.safe_load`` reads it back unchanged.
"""
from __future__ import annotations

import json
import re

import numba
import numpy as np

from .._json import json_default


def _yaml_scalar(o) -> str:
    if isinstance(o, np.generic):
        o = o.item()
    if o is None:
        return "null"
    if isinstance(o, bool):
        return "true" if o else "false"
    if isinstance(o, int):
        return str(o)
    if isinstance(o, float):
        if o != o:
            return ".nan"
        if o in (float("inf"), float("-inf")):
            return ".inf" if o > 0 else "-.inf"
        r = repr(o)
        # YAML 1.1 (PyYAML) reads a float only with a '.' in the mantissa: 1e-05 -> 1.0e-05
        if "." not in r:
            m, e = (r.split("e") + [""])[:2]
            r = f"{m}.0e{e}" if e else f"{m}.0"
        return r
    if isinstance(o, str):
        return json.dumps(o)  # a JSON string is a valid YAML double-quoted scalar
    raise TypeError(f"cannot serialise {type(o).__name__}")


def _yaml_flow(o) -> str:
    if isinstance(o, dict):
        return "{" + ", ".join(f"{json.dumps(str(k))}: {_yaml_flow(v)}" for k, v in o.items()) + "}"
    if isinstance(o, (list, tuple)):
        return "[" + ", ".join(_yaml_flow(v) for v in o) + "]"
    return _yaml_scalar(o)


# A JSON string token (double-quoted, with escapes), kept apart so no number fix touches it.
_JSON_STRING = re.compile(r'("(?:[^"\\]|\\.)*")')
# A float written without a '.' in its mantissa (1e-05): YAML 1.1 (PyYAML) would read a string.
_DIGIT_E = re.compile(r"\d[eE]")
_BARE_EXP = re.compile(r"(?<![\w.])(-?\d+)([eE][-+]?\d+)")


def _fix_exponents(text: str) -> str:
    # A float repr with an exponent always has "e-" or "e+"; ``in`` is a fast substring scan
    # (a regex scan of a floor grid's text cost ~0.2 ms), so the usual case costs nothing.
    if ("e-" not in text and "e+" not in text) or _DIGIT_E.search(text) is None:
        return text
    parts = _JSON_STRING.split(text)
    parts[::2] = [_BARE_EXP.sub(r"\1.0\2", p) for p in parts[::2]]
    return "".join(parts)


def dump_compact(d: dict) -> str:
    """YAML text of a mapping of plain data: one line per top-level key, flow style below.

    Each value is JSON text from the C encoder (JSON is YAML flow syntax; floats keep their
    ``repr``), with floats such as ``1e-05`` written ``1.0e-05`` for YAML 1.1; NaN or infinities
    fall back to the small Python emitter (``.nan``/``.inf``). ``yaml.safe_load`` of the text
    gives back the same mapping (tests/dataset, tests/scene).
    """
    try:
        return _fix_exponents("".join(
            f"{json.dumps(str(k))}: {json.dumps(v, allow_nan=False, default=json_default)}\n"
            for k, v in d.items()))
    except ValueError:  # NaN / inf
        return _slow_yaml(d)


def _slow_yaml(d: dict) -> str:
    return "".join(f"{json.dumps(str(k))}: {_yaml_flow(v)}\n" for k, v in d.items())


# ---- fixed-point arrays (a floor grid: ~1,000 numbers rounded to 0.1 mm / 1e-3 A·m²) ----------


@numba.njit(cache=True, nogil=True)
def _fixed_point_bytes(a, out):  # pragma: no cover - compiled
    """Write the JSON text of the 2-D array ``a`` (nested lists) into ``out`` (uint8, at least
    ``a.size · 24 + 2`` bytes) as repr writes each value, and return its length; −1 when a
    value is not a ``round(x, 4)`` double below 1e9 in magnitude (see :func:`fixed_point_json`)."""
    n, c = a.shape
    pos = 0
    out[pos] = 91  # [
    pos += 1
    digits = np.empty(10, dtype=np.uint8)
    for i in range(n):
        if i > 0:
            out[pos] = 44  # ,
            out[pos + 1] = 32
            pos += 2
        out[pos] = 91
        pos += 1
        for j in range(c):
            if j > 0:
                out[pos] = 44
                out[pos + 1] = 32
                pos += 2
            x = a[i, j]
            if not (abs(x) < 1e9):
                return -1
            kf = np.rint(x * 1e4)
            if kf / 1e4 != x:
                return -1
            if x < 0.0 or (x == 0.0 and np.signbit(x)):
                out[pos] = 45  # -
                pos += 1
            k = np.int64(abs(kf))
            ip = k // 10000
            fp = k - ip * 10000
            nd = 0
            while True:
                digits[nd] = 48 + ip % 10
                nd += 1
                ip //= 10
                if ip == 0:
                    break
            for d in range(nd - 1, -1, -1):
                out[pos] = digits[d]
                pos += 1
            out[pos] = 46  # .
            pos += 1
            div = 1000
            while True:  # at least one decimal, then until only zeros are left
                out[pos] = 48 + (fp // div) % 10
                pos += 1
                fp %= div
                div //= 10
                if fp == 0 or div == 0:
                    break
        out[pos] = 93  # ]
        pos += 1
    out[pos] = 93
    return pos + 1


def fixed_point_json(a: np.ndarray) -> str | None:
    """``json.dumps(a.tolist())`` of a 2-D float array whose values all have at most 4 decimals
    (exactly ``round(x, 4)`` doubles) and magnitudes below 1e9; None otherwise (the caller falls
    back to ``json.dumps``). Compiled: ~30× faster than formatting each float in Python.

    Why the text is ``repr``'s: a double ``a = fl(k/10⁴)`` with ``|a| < 1e9`` is the rounding of
    exactly one 4-decimal number (doubles there are < 1.2e-7 apart), and any decimal with fewer
    significant digits is another point of the 10⁻⁴ grid, ≥ 10⁻⁴ away; so the shortest string
    that reads back as ``a`` — what ``repr`` writes — is ``k/10⁴`` with its trailing zeros
    dropped (at least one decimal kept), in fixed notation (repr switches to exponents only
    below 1e-4 or from 1e16 on).
    """
    a = np.asarray(a)
    if a.dtype != np.float64 or a.ndim != 2 or (a.size == 0 and a.shape[0] > 0):
        return None
    out = np.empty(a.size * 24 + 2 * a.shape[0] + 2, dtype=np.uint8)
    m = _fixed_point_bytes(np.ascontiguousarray(a), out)
    return None if m < 0 else out[:m].tobytes().decode("ascii")


def _dipole_array_json(s) -> str:
    """A DipoleArray source's mapping as JSON text, its arrays through :func:`fixed_point_json`
    (the key order of ``maggen.scene._io.scene_to_raw_dict``: kind, positions, moments, name)."""
    P, M = s.arrays()
    tp, tm = fixed_point_json(P), fixed_point_json(M)
    return (f'{{"kind": "dipole_array", "positions": {tp if tp is not None else json.dumps(s.positions)}, '
            f'"moments": {tm if tm is not None else json.dumps(s.moments)}, "name": {json.dumps(s.name)}}}')


def dump_compact_scene(raw: dict, sources: tuple) -> str:
    """:func:`dump_compact` of a scene's mapping (``_io.scene_to_raw_dict``) whose ``sources``
    entry is written from the source objects, floor grids by :func:`fixed_point_json`."""
    try:
        parts = [f"{json.dumps(str(k))}: {json.dumps(v, allow_nan=False, default=json_default)}\n"
                 for k, v in raw.items() if k != "sources"]
        src = [_dipole_array_json(s) if s.kind == "dipole_array"
               else json.dumps(d, allow_nan=False, default=json_default) for s, d in zip(sources, raw["sources"])]
    except ValueError:  # NaN / inf
        return _slow_yaml(raw)
    parts.append('"sources": [' + ", ".join(src) + "]\n")
    return _fix_exponents("".join(parts))
