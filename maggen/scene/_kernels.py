"""Compiled field kernels (numba). Private: the engine packs sources into flat arrays.

All kernels take points as structure-of-arrays ``px, py, pz`` (N,) m, world frame, and *add*
their field, in µT, into ``bx, by, bz`` (N,). Looping sources outside and points inside keeps
the inner loop branch-light and contiguous, which LLVM vectorises. ``error_model="numpy"``
drops numba's Python-style zero-division checks, which would otherwise stop vectorisation;
the kernels guard their own singular points.
"""
from __future__ import annotations

import numba as nb
import numpy as np

# µ0 / 4π in T·m/A, times 1e6 for µT.
K_UT = 0.1


@nb.njit(cache=True, fastmath=True, error_model="numpy")
def add_dipoles(px, py, pz, cen, mom, bx, by, bz):
    """Point dipoles ``cen`` (M, 3) m with moments ``mom`` (M, 3) A·m²; a point exactly on a
    dipole gets no contribution from it (the field is singular there)."""
    n = px.shape[0]
    for j in range(cen.shape[0]):
        cx, cy, cz = cen[j, 0], cen[j, 1], cen[j, 2]
        mx, my, mz = mom[j, 0], mom[j, 1], mom[j, 2]
        for i in range(n):
            x = px[i] - cx
            y = py[i] - cy
            z = pz[i] - cz
            r2 = x * x + y * y + z * z
            if r2 > 0.0:
                inv2 = 1.0 / r2
                inv3 = K_UT * inv2 * np.sqrt(inv2)
                mr = 3.0 * (mx * x + my * y + mz * z) * inv2
                bx[i] += inv3 * (mr * x - mx)
                by[i] += inv3 * (mr * y - my)
                bz[i] += inv3 * (mr * z - mz)


@nb.njit(cache=True, fastmath=True, error_model="numpy")
def add_multipoles(px, py, pz, cen, mom, shp, rfar2, bx, by, bz, near, counts):
    """Dipole + octupole far field of finite bodies.

    ``cen`` (F, 3) m centres, ``mom`` (F, 3) A·m² moments, ``shp`` (F, 3, 3) m² traceless shape
    tensors ∫(3xxᵀ − |x|²I)dV/V (world frame), ``rfar2`` (F,) m²: points closer than that to
    the centre get no contribution here; instead ``near[f, i]`` is set to 1 and ``counts[f]``
    counts them, for an exact closed-form evaluation by the caller.

    For a uniformly magnetised body B = (1/4π)∇(J·∇Φ) outside, with Φ the body's Newtonian
    potential V/r + xᵀqx/(2r⁵) + …; the second term gives the octupole correction
    µ0/4π [q m r⁻⁵ − 5((m·qx) x + (m·x) qx) r⁻⁷ − 5/2 (xᵀqx) m r⁻⁷ + 35/2 (xᵀqx)(m·x) x r⁻⁹].
    The inner loop is branch-free (near points are evaluated at the far radius and weighted by
    0) so that it vectorises.
    """
    n = px.shape[0]
    for f in range(cen.shape[0]):
        cx, cy, cz = cen[f, 0], cen[f, 1], cen[f, 2]
        mx, my, mz = mom[f, 0], mom[f, 1], mom[f, 2]
        s00, s01, s02 = shp[f, 0, 0], shp[f, 0, 1], shp[f, 0, 2]
        s11, s12, s22 = shp[f, 1, 1], shp[f, 1, 2], shp[f, 2, 2]
        qmx = s00 * mx + s01 * my + s02 * mz
        qmy = s01 * mx + s11 * my + s12 * mz
        qmz = s02 * mx + s12 * my + s22 * mz
        lim = rfar2[f]
        cnt = 0
        for i in range(n):
            x = px[i] - cx
            y = py[i] - cy
            z = pz[i] - cz
            r2 = x * x + y * y + z * z
            is_near = r2 < lim
            near[f, i] = is_near
            cnt += is_near
            w = 0.0 if is_near else 1.0
            r2c = lim if is_near else r2
            inv2 = 1.0 / r2c
            inv3 = w * K_UT * inv2 * np.sqrt(inv2)
            mx_ = mx * x + my * y + mz * z
            mr = 3.0 * mx_ * inv2
            qx = s00 * x + s01 * y + s02 * z
            qy = s01 * x + s11 * y + s12 * z
            qz = s02 * x + s12 * y + s22 * z
            xqx = x * qx + y * qy + z * qz
            mqx = mx * qx + my * qy + mz * qz
            inv5 = inv3 * inv2
            a = 5.0 * inv2
            c1 = -a * mqx + 17.5 * xqx * mx_ * inv2 * inv2
            c2 = -a * mx_
            c3 = -2.5 * xqx * inv2
            bx[i] += inv3 * (mr * x - mx) + inv5 * (qmx + c1 * x + c2 * qx + c3 * mx)
            by[i] += inv3 * (mr * y - my) + inv5 * (qmy + c1 * y + c2 * qy + c3 * my)
            bz[i] += inv3 * (mr * z - mz) + inv5 * (qmz + c1 * z + c2 * qz + c3 * mz)
        counts[f] = cnt


@nb.njit(cache=True, fastmath=True, error_model="numpy")
def add_segments(px, py, pz, a, b, cur, bx, by, bz):
    """Straight current segments from ``a`` (S, 3) to ``b`` (S, 3) m carrying ``cur`` (S,) A —
    exact Biot–Savart closed form; zero on the conductor's own line (as magpylib)."""
    n = px.shape[0]
    for s in range(a.shape[0]):
        ax, ay, az = a[s, 0], a[s, 1], a[s, 2]
        bbx, bby, bbz = b[s, 0], b[s, 1], b[s, 2]
        k = K_UT * cur[s]
        for i in range(n):
            r1x = px[i] - ax
            r1y = py[i] - ay
            r1z = pz[i] - az
            r2x = px[i] - bbx
            r2y = py[i] - bby
            r2z = pz[i] - bbz
            n1 = np.sqrt(r1x * r1x + r1y * r1y + r1z * r1z)
            n2 = np.sqrt(r2x * r2x + r2y * r2y + r2z * r2z)
            cx = r1y * r2z - r1z * r2y
            cy = r1z * r2x - r1x * r2z
            cz = r1x * r2y - r1y * r2x
            c2 = cx * cx + cy * cy + cz * cz
            nn = n1 * n2
            if c2 <= 1e-24 * nn * nn or nn == 0.0:
                continue
            f = k * (n1 + n2) / (nn * (nn + r1x * r2x + r1y * r2y + r1z * r2z))
            bx[i] += f * cx
            by[i] += f * cy
            bz[i] += f * cz


@nb.njit(cache=True, fastmath=True, error_model="numpy", nogil=True)
def add_dipoles_f32(px, py, pz, cen, mom, bx, by, bz, block=32):
    """:func:`add_dipoles` in float32 arithmetic: 3× the pairs per second (8-wide vectors, the
    fast reciprocal square root); relative error a few 1e-6 of the field instead of ~1e-15 (see
    ``FieldEngine(dipole_precision="float32")``).

    ``px, py, pz`` (N,) and ``cen``, ``mom`` are float32 (coordinates relative to a nearby
    origin); ``bx, by, bz`` (N,) float64. Each ``block`` of sources is summed in float32 and
    then added to the float64 field, so rounding does not grow with the number of sources.
    """
    n = px.shape[0]
    k = np.float32(K_UT)
    three = np.float32(3.0)
    sx = np.empty(n, dtype=np.float32)
    sy = np.empty(n, dtype=np.float32)
    sz = np.empty(n, dtype=np.float32)
    for j0 in range(0, cen.shape[0], block):
        sx[:] = 0.0
        sy[:] = 0.0
        sz[:] = 0.0
        for j in range(j0, min(j0 + block, cen.shape[0])):
            cx, cy, cz = cen[j, 0], cen[j, 1], cen[j, 2]
            mx, my, mz = mom[j, 0], mom[j, 1], mom[j, 2]
            for i in range(n):
                x = px[i] - cx
                y = py[i] - cy
                z = pz[i] - cz
                r2 = x * x + y * y + z * z
                if r2 > np.float32(0.0):
                    s = np.float32(1.0) / np.sqrt(r2)
                    inv2 = s * s
                    inv3 = k * inv2 * s
                    mr = three * (mx * x + my * y + mz * z) * inv2
                    sx[i] += inv3 * (mr * x - mx)
                    sy[i] += inv3 * (mr * y - my)
                    sz[i] += inv3 * (mr * z - mz)
        for i in range(n):
            bx[i] += sx[i]
            by[i] += sy[i]
            bz[i] += sz[i]
