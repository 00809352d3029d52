"""The inertial EKF's arithmetic on one vehicle, compiled (numba): an interval's propagation,
a transition's transport of a covariance, a pose's fusion, the error between two states, a
correction carried to a later state, the covariance's check, the IMU samples taken and the
estimate. The scalar filter (``ekf``) calls them for its one vehicle and the batch
(``ekf_batch``) loops them over its vehicles, so both run the same sums in the same order.

Why compiled: the filter's matrices are 15 x 15 and its vectors 3 long; numpy's cost per call
on arrays that small (1-7 us) was most of the filter's time, in a batch as one by one.
Compiled on first use and cached beside this file (``cache=True``: a later process loads it).

A transition is kept as its nine moving rows phi (9, 15): the rows of the biases' errors are
the identity's.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from quad_ftc_ros.core.timebase import NS_PER_S

compiled = numba.njit(cache=True, nogil=True)


def noises(params) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The noise the kernels take, from the filter's parameters (InertialEkfParams): a pose's
    variances (6,) for ``fuse``, and an interval's on the covariance's diagonal (15,) by the
    sum of dt^2 and by the span for ``interval``."""
    pose = np.array([params.position_noise ** 2] * 3 + [params.attitude_noise ** 2] * 3)
    by_sq = np.repeat([0.0, params.accel_noise ** 2, params.gyro_noise ** 2, 0.0, 0.0], 3)
    by_span = np.repeat([0.0, 0.0, 0.0, params.gyro_bias_walk ** 2,
                         params.accel_bias_walk ** 2], 3)
    return pose, by_sq, by_span


@compiled
def exp_rows(x, y, z):
    """The rotation matrix of the rotation vector (x, y, z) (Rodrigues; below 1e-9 rad its
    first order form), as nine floats by rows."""
    xx, yy, zz = x * x, y * y, z * z
    angle = math.sqrt(xx + yy + zz)
    if angle < 1e-9:
        return 1.0, -z, y, z, 1.0, -x, -y, x, 1.0
    a = math.sin(angle) / angle
    b = (1.0 - math.cos(angle)) / angle ** 2
    xy, xz, yz = b * x * y, b * x * z, b * y * z
    return (1.0 - b * (yy + zz), xy - a * z, xz + a * y,
            xy + a * z, 1.0 - b * (xx + zz), yz - a * x,
            xz - a * y, yz + a * x, 1.0 - b * (xx + yy))


@compiled
def transport(phi, cov, out):
    """out = Phi C Phi^T for Phi given by its nine moving rows ``phi`` (9, 15) and a symmetric
    C (15, 15): the moving rows' products, the bias block C's own; exactly symmetric."""
    top = np.zeros((9, 15))                 # the moving rows of Phi C, row by row of C
    for i in range(9):
        for k in range(15):
            a = phi[i, k]
            if a != 0.0:                    # (about half of a transition's entries are 0)
                for j in range(15):
                    top[i, j] += a * cov[k, j]
    block = np.zeros((9, 9))                # its moving rows by Phi^T's moving columns
    for j in range(9):
        for k in range(15):
            b = phi[j, k]
            if b != 0.0:
                for i in range(j + 1):
                    block[i, j] += top[i, k] * b
    for i in range(9):
        for j in range(i, 9):
            out[i, j] = block[i, j]
            out[j, i] = block[i, j]
        for j in range(9, 15):
            out[i, j] = top[i, j]
            out[j, i] = top[i, j]           # (C symmetric: C_b Phi^T = (Phi C_b)^T)
    for i in range(9, 15):
        for j in range(9, 15):
            out[i, j] = cov[i, j]


@compiled
def interval(stamps, data, count, start, end, p, v, r, bg, ba, cov, gravity, noise_sq,
             noise_span, p_out, v_out, r_out, phi_out, cov_out):
    """Propagate one state from stamp ``start`` [ns] through the first ``count`` samples
    (stamps (N,) [ns], data (N, 6): gyro, specific force) to ``end`` [ns]: each sample spans
    from the one before (``start`` for the first) to its stamp, the last to ``end`` when it
    spans it; a sample at or before the running time moves nothing. The nominal state (p, v,
    r; the biases bg, ba held) moves sample by sample; the covariance once, by the interval's
    transition to first order in each sample's dt (the dt^2 terms of each sample left out):
    with R_k after sample k, U the sum of R_k f_k dt_k and S of R_k dt_k, (v, theta) is
    -[U]x R_0, (v, b_a) -S, (theta, theta) R_m^T R_0, (theta, b_g) -R_m^T S, and the position
    rows hold the running sums of those over dt. The noise on the diagonal: ``noise_sq`` (15,)
    by the sum of dt^2, ``noise_span`` (15,) by the span. Writes the state at ``end`` into the
    ``_out`` arrays."""
    q00, q01, q02 = r[0, 0], r[0, 1], r[0, 2]         # R_0
    q10, q11, q12 = r[1, 0], r[1, 1], r[1, 2]
    q20, q21, q22 = r[2, 0], r[2, 1], r[2, 2]
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = q00, q01, q02, q10, q11, q12, q20, q21, q22
    bg0, bg1, bg2 = bg[0], bg[1], bg[2]
    ba0, ba1, ba2 = ba[0], ba[1], ba[2]
    px, py, pz = p[0], p[1], p[2]
    vx, vy, vz = v[0], v[1], v[2]
    ux = uy = uz = wx = wy = wz = 0.0
    s00 = s01 = s02 = s10 = s11 = s12 = s20 = s21 = s22 = 0.0
    p00 = p01 = p02 = p10 = p11 = p12 = p20 = p21 = p22 = 0.0
    t, span, sq = start, 0.0, 0.0
    for n in range(count):
        if stamps[n] <= t:
            continue             # all before the start (a pose's within the interval)
        stamp = min(stamps[n], end)
        dt = (stamp - t) / NS_PER_S
        t = stamp
        e00, e01, e02, e10, e11, e12, e20, e21, e22 = exp_rows(
            (data[n, 0] - bg0) * dt, (data[n, 1] - bg1) * dt, (data[n, 2] - bg2) * dt)
        r00, r01, r02 = (r00 * e00 + r01 * e10 + r02 * e20, r00 * e01 + r01 * e11 + r02 * e21,
                         r00 * e02 + r01 * e12 + r02 * e22)
        r10, r11, r12 = (r10 * e00 + r11 * e10 + r12 * e20, r10 * e01 + r11 * e11 + r12 * e21,
                         r10 * e02 + r11 * e12 + r12 * e22)
        r20, r21, r22 = (r20 * e00 + r21 * e10 + r22 * e20, r20 * e01 + r21 * e11 + r22 * e21,
                         r20 * e02 + r21 * e12 + r22 * e22)
        fx, fy, fz = data[n, 3] - ba0, data[n, 4] - ba1, data[n, 5] - ba2
        sx = (r00 * fx + r01 * fy + r02 * fz) * dt
        sy = (r10 * fx + r11 * fy + r12 * fz) * dt
        sz = (r20 * fx + r21 * fy + r22 * fz) * dt
        dvz = sz + gravity * dt
        px += (vx + 0.5 * sx) * dt
        py += (vy + 0.5 * sy) * dt
        pz += (vz + 0.5 * dvz) * dt
        vx, vy, vz = vx + sx, vy + sy, vz + dvz
        wx, wy, wz = wx + ux * dt, wy + uy * dt, wz + uz * dt
        ux, uy, uz = ux + sx, uy + sy, uz + sz
        p00, p01, p02 = p00 + s00 * dt, p01 + s01 * dt, p02 + s02 * dt
        p10, p11, p12 = p10 + s10 * dt, p11 + s11 * dt, p12 + s12 * dt
        p20, p21, p22 = p20 + s20 * dt, p21 + s21 * dt, p22 + s22 * dt
        s00, s01, s02 = s00 + r00 * dt, s01 + r01 * dt, s02 + r02 * dt
        s10, s11, s12 = s10 + r10 * dt, s11 + r11 * dt, s12 + r12 * dt
        s20, s21, s22 = s20 + r20 * dt, s21 + r21 * dt, s22 + r22 * dt
        span += dt
        sq += dt * dt
    phi = phi_out
    phi[:, :] = 0.0
    for axis in range(3):
        phi[axis, axis] = phi[3 + axis, 3 + axis] = 1.0
        phi[axis, 3 + axis] = span
    # (p, theta) = -[W]x R_0 and (v, theta) = -[U]x R_0
    phi[0, 6], phi[0, 7], phi[0, 8] = wz * q10 - wy * q20, wz * q11 - wy * q21, wz * q12 - wy * q22
    phi[1, 6], phi[1, 7], phi[1, 8] = wx * q20 - wz * q00, wx * q21 - wz * q01, wx * q22 - wz * q02
    phi[2, 6], phi[2, 7], phi[2, 8] = wy * q00 - wx * q10, wy * q01 - wx * q11, wy * q02 - wx * q12
    phi[3, 6], phi[3, 7], phi[3, 8] = uz * q10 - uy * q20, uz * q11 - uy * q21, uz * q12 - uy * q22
    phi[4, 6], phi[4, 7], phi[4, 8] = ux * q20 - uz * q00, ux * q21 - uz * q01, ux * q22 - uz * q02
    phi[5, 6], phi[5, 7], phi[5, 8] = uy * q00 - ux * q10, uy * q01 - ux * q11, uy * q02 - ux * q12
    # (theta, theta) = R_m^T R_0 and (theta, b_g) = -R_m^T S
    phi[6, 6] = r00 * q00 + r10 * q10 + r20 * q20
    phi[6, 7] = r00 * q01 + r10 * q11 + r20 * q21
    phi[6, 8] = r00 * q02 + r10 * q12 + r20 * q22
    phi[7, 6] = r01 * q00 + r11 * q10 + r21 * q20
    phi[7, 7] = r01 * q01 + r11 * q11 + r21 * q21
    phi[7, 8] = r01 * q02 + r11 * q12 + r21 * q22
    phi[8, 6] = r02 * q00 + r12 * q10 + r22 * q20
    phi[8, 7] = r02 * q01 + r12 * q11 + r22 * q21
    phi[8, 8] = r02 * q02 + r12 * q12 + r22 * q22
    phi[6, 9] = -(r00 * s00 + r10 * s10 + r20 * s20)
    phi[6, 10] = -(r00 * s01 + r10 * s11 + r20 * s21)
    phi[6, 11] = -(r00 * s02 + r10 * s12 + r20 * s22)
    phi[7, 9] = -(r01 * s00 + r11 * s10 + r21 * s20)
    phi[7, 10] = -(r01 * s01 + r11 * s11 + r21 * s21)
    phi[7, 11] = -(r01 * s02 + r11 * s12 + r21 * s22)
    phi[8, 9] = -(r02 * s00 + r12 * s10 + r22 * s20)
    phi[8, 10] = -(r02 * s01 + r12 * s11 + r22 * s21)
    phi[8, 11] = -(r02 * s02 + r12 * s12 + r22 * s22)
    # (p, b_a) = -P and (v, b_a) = -S
    phi[0, 12], phi[0, 13], phi[0, 14] = -p00, -p01, -p02
    phi[1, 12], phi[1, 13], phi[1, 14] = -p10, -p11, -p12
    phi[2, 12], phi[2, 13], phi[2, 14] = -p20, -p21, -p22
    phi[3, 12], phi[3, 13], phi[3, 14] = -s00, -s01, -s02
    phi[4, 12], phi[4, 13], phi[4, 14] = -s10, -s11, -s12
    phi[5, 12], phi[5, 13], phi[5, 14] = -s20, -s21, -s22
    transport(phi, cov, cov_out)
    for i in range(15):
        cov_out[i, i] += noise_sq[i] * sq + noise_span[i] * span
    p_out[0], p_out[1], p_out[2] = px, py, pz
    v_out[0], v_out[1], v_out[2] = vx, vy, vz
    r_out[0, 0], r_out[0, 1], r_out[0, 2] = r00, r01, r02
    r_out[1, 0], r_out[1, 1], r_out[1, 2] = r10, r11, r12
    r_out[2, 0], r_out[2, 1], r_out[2, 2] = r20, r21, r22


@compiled
def intervals(stamps, data, counts, start, end, p, v, r, bg, ba, cov, gravity, noise_sq,
              noise_span, p_out, v_out, r_out, phi_out, cov_out):
    """``interval`` of each of S vehicles (every argument but gravity and the noises with a
    first axis of S)."""
    for s in range(len(counts)):
        interval(stamps[s], data[s], counts[s], start[s], end[s], p[s], v[s], r[s], bg[s],
                 ba[s], cov[s], gravity, noise_sq, noise_span, p_out[s], v_out[s], r_out[s],
                 phi_out[s], cov_out[s])


@compiled
def moved(transport_rows, dx, change, p, v, r, bg, ba, cov, p_out, v_out, r_out, bg_out,
          ba_out, cov_out):
    """A state (p, v, r, bg, ba, cov) with a correction (error dx (15,), the covariance's change
    ``change``) carried to it by a transition given by its nine moving rows: the error moves by
    T dx (the biases' by their own), the covariance by T change T^T (``applied``). Writes into
    the ``_out`` arrays (which may be the inputs)."""
    d = np.empty(15)
    carried = np.empty((15, 15))
    carried_error(transport_rows, dx, d)
    transport(transport_rows, change, carried)
    applied(d, carried, p, v, r, bg, ba, cov, p_out, v_out, r_out, bg_out, ba_out, cov_out)


@compiled
def carried_error(transport_rows, dx, out):
    """out = T dx for T given by its nine moving rows (the biases' errors their own)."""
    for i in range(9):
        acc = 0.0
        for k in range(15):
            acc += transport_rows[i, k] * dx[k]
        out[i] = acc
    for i in range(9, 15):
        out[i] = dx[i]


@compiled
def applied(d, carried, p, v, r, bg, ba, cov, p_out, v_out, r_out, bg_out, ba_out, cov_out):
    """A state with a correction already carried to it (the error d (15,), the covariance's
    change ``carried``) added: the attitude as r Exp(dtheta), the covariance symmetrized.
    Writes into the ``_out`` arrays (which may be the inputs)."""
    for i in range(15):
        for j in range(i, 15):
            value = 0.5 * ((cov[i, j] + carried[i, j]) + (cov[j, i] + carried[j, i]))
            cov_out[i, j] = value
            cov_out[j, i] = value
    shifted(d, p, v, r, bg, ba, p_out, v_out, r_out, bg_out, ba_out)


@compiled
def shifted(d, p, v, r, bg, ba, p_out, v_out, r_out, bg_out, ba_out):
    """The nominal state (p, v, r, bg, ba) moved by the error d (15,): the attitude as
    r Exp(dtheta), the rest added. Writes into the ``_out`` arrays (which may be the inputs)."""
    times_exp(r, d[6], d[7], d[8], r_out)
    for a in range(3):
        p_out[a] = p[a] + d[a]
        v_out[a] = v[a] + d[3 + a]
        bg_out[a] = bg[a] + d[9 + a]
        ba_out[a] = ba[a] + d[12 + a]


@compiled
def times_exp(r, x, y, z, out):
    """out = r Exp((x, y, z)) (``out`` may be ``r``)."""
    e00, e01, e02, e10, e11, e12, e20, e21, e22 = exp_rows(x, y, z)
    for i in range(3):
        a, b, c = r[i, 0], r[i, 1], r[i, 2]
        out[i, 0] = a * e00 + b * e10 + c * e20
        out[i, 1] = a * e01 + b * e11 + c * e21
        out[i, 2] = a * e02 + b * e12 + c * e22


@compiled
def log_rows(r, m, out):
    """out = Log(r^T m): the rotation vector (3,) of the rotation from r to m."""
    d = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            d[i, j] = r[0, i] * m[0, j] + r[1, i] * m[1, j] + r[2, i] * m[2, j]
    cos = min(1.0, max(-1.0, (d[0, 0] + d[1, 1] + d[2, 2] - 1.0) / 2.0))
    angle = math.acos(cos)
    scale = 1.0 if angle < 1e-9 else angle / math.sin(angle)
    out[0] = scale * ((d[2, 1] - d[1, 2]) / 2.0)
    out[1] = scale * ((d[0, 2] - d[2, 0]) / 2.0)
    out[2] = scale * ((d[1, 0] - d[0, 1]) / 2.0)


@compiled
def error(p, v, r, bg, ba, p_to, v_to, r_to, bg_to, ba_to, out):
    """The error state (15,) from one nominal state to another: the differences, the
    attitude's as Log(r^T r_to)."""
    for a in range(3):
        out[a] = p_to[a] - p[a]
        out[3 + a] = v_to[a] - v[a]
        out[9 + a] = bg_to[a] - bg[a]
        out[12 + a] = ba_to[a] - ba[a]
    log_rows(r, r_to, out[6:9])


@compiled
def errors(p, v, r, bg, ba, p_to, v_to, r_to, bg_to, ba_to, out):
    """``error`` of each of S pairs of states (every argument with a first axis of S)."""
    for s in range(len(out)):
        error(p[s], v[s], r[s], bg[s], ba[s], p_to[s], v_to[s], r_to[s], bg_to[s], ba_to[s],
              out[s])


@compiled
def inverse_spd(s):
    """The inverse of a small symmetric positive definite matrix, by its Cholesky factor:
    S^-1 = L^-T L^-1 (nan where S is not positive definite)."""
    n = s.shape[0]
    low = np.zeros((n, n))
    for j in range(n):
        acc = s[j, j]
        for k in range(j):
            acc -= low[j, k] * low[j, k]
        low[j, j] = math.sqrt(acc) if acc > 0.0 else math.nan
        for i in range(j + 1, n):
            acc = s[i, j]
            for k in range(j):
                acc -= low[i, k] * low[j, k]
            low[i, j] = acc / low[j, j]
    inv_low = np.zeros((n, n))              # L^-1, lower triangular
    for j in range(n):
        inv_low[j, j] = 1.0 / low[j, j]
        for i in range(j + 1, n):
            acc = 0.0
            for k in range(j, i):
                acc -= low[i, k] * inv_low[k, j]
            inv_low[i, j] = acc / low[i, i]
    out = np.empty((n, n))
    for i in range(n):
        for j in range(i, n):
            acc = 0.0
            for k in range(j, n):
                acc += inv_low[k, i] * inv_low[k, j]
            out[i, j] = acc
            out[j, i] = acc
    return out


@compiled
def fuse(position, r_meas, noise, p, v, r, bg, ba, cov, p_out, v_out, r_out, bg_out, ba_out,
         cov_out):
    """A pose (position (3,), attitude r_meas (3, 3), its noise variances (6,)) fused into a
    state: H selects the position and attitude errors; the covariance by the Joseph form
    multiplied out, P - K C^T - C K^T + K S K^T with C = P H^T (it holds for any K, so it
    keeps the Joseph form's guard against a gain that is not quite optimal), symmetrized.
    Writes into the ``_out`` arrays; returns the pose's NIS (6 dof)."""
    residual = np.empty(6)
    for a in range(3):
        residual[a] = position[a] - p[a]
    log_rows(r, r_meas, residual[3:])
    measured = (0, 1, 2, 6, 7, 8)
    c = np.empty((15, 6))                   # P H^T
    for i in range(15):
        for j in range(6):
            c[i, j] = cov[i, measured[j]]
    s = np.empty((6, 6))
    for i in range(6):
        for j in range(6):
            s[i, j] = c[measured[i], j]
        s[i, i] += noise[i]
    s_inv = inverse_spd(s)
    nis = 0.0
    for i in range(6):
        for j in range(6):
            nis += residual[i] * s_inv[i, j] * residual[j]
    gain = np.zeros((15, 6))                # K = C S^-1
    gs = np.zeros((15, 6))                  # K S
    for i in range(15):
        for k in range(6):
            a = c[i, k]
            for j in range(6):
                gain[i, j] += a * s_inv[k, j]
        for k in range(6):
            a = gain[i, k]
            for j in range(6):
                gs[i, j] += a * s[k, j]
    dx = np.zeros(15)
    for i in range(15):
        for k in range(6):
            dx[i] += gain[i, k] * residual[k]
    for i in range(15):
        for j in range(i, 15):
            spread_ij = spread_ji = joseph = 0.0
            for k in range(6):
                spread_ij += gain[i, k] * c[j, k]
                spread_ji += gain[j, k] * c[i, k]
                joseph += gs[i, k] * gain[j, k]
            value = cov[i, j] - spread_ij - spread_ji + joseph
            cov_out[i, j] = value
            cov_out[j, i] = value
    shifted(dx, p, v, r, bg, ba, p_out, v_out, r_out, bg_out, ba_out)
    return nis


@compiled
def fuse_each(position, r_meas, noise, p, v, r, bg, ba, cov, p_out, v_out, r_out, bg_out,
              ba_out, cov_out, nis):
    """``fuse`` of each of S states and poses (every argument but ``noise`` with a first
    axis of S); their NIS into ``nis`` (S,)."""
    for s in range(len(nis)):
        nis[s] = fuse(position[s], r_meas[s], noise, p[s], v[s], r[s], bg[s], ba[s], cov[s],
                      p_out[s], v_out[s], r_out[s], bg_out[s], ba_out[s], cov_out[s])


@compiled
def holds(cov):
    """Whether a covariance is still one: finite, and positive definite (its Cholesky
    factorization runs to the end)."""
    n = cov.shape[0]
    for i in range(n):
        for j in range(n):
            if not math.isfinite(cov[i, j]):
                return False
    low = np.zeros((n, n))
    for j in range(n):
        acc = cov[j, j]
        for k in range(j):
            acc -= low[j, k] * low[j, k]
        if not acc > 0.0:
            return False
        low[j, j] = math.sqrt(acc)
        for i in range(j + 1, n):
            acc = cov[i, j]
            for k in range(j):
                acc -= low[i, k] * low[j, k]
            low[i, j] = acc / low[j, j]
    return True


@compiled
def holds_each(cov, out):
    """``holds`` of each of S covariances (S, 15, 15) into ``out`` (S,)."""
    for s in range(len(out)):
        out[s] = holds(cov[s])


@compiled
def carry(ring_p, ring_v, ring_r, ring_bg, ring_ba, ring_cov, ring_phi, start, rows, after,
          newest, dx, change, newest_cov):
    """A fusion's correction (dx (S, 15), the covariance's change (S, 15, 15)) carried, in
    place, to each state of vehicle rows[s] from logical position after[s] to newest[s] of
    the batch filter's ring (fields (C, B, ...); vehicle b's logical position i in slot
    (start[b] + i) % C), from each state to the next by the transition stored in the next
    (d_o = Phi_o d_(o-1), change_o = Phi_o change_(o-1) Phi_o^T: the transport of the product
    of the transitions, one at a time). The newest carried covariance of each into
    ``newest_cov`` (S, 15, 15), for the caller's check."""
    capacity = ring_phi.shape[0]
    d, d_next = np.empty(15), np.empty(15)
    carried, carried_next = np.empty((15, 15)), np.empty((15, 15))
    for s in range(len(rows)):
        b = rows[s]
        d[:] = dx[s]
        carried[:, :] = change[s]
        for position in range(after[s], newest[s] + 1):
            slot = (start[b] + position) % capacity
            phi = ring_phi[slot, b]
            carried_error(phi, d, d_next)
            transport(phi, carried, carried_next)
            d, d_next = d_next, d
            carried, carried_next = carried_next, carried
            applied(d, carried, ring_p[slot, b], ring_v[slot, b], ring_r[slot, b],
                    ring_bg[slot, b], ring_ba[slot, b], ring_cov[slot, b], ring_p[slot, b],
                    ring_v[slot, b], ring_r[slot, b], ring_bg[slot, b], ring_ba[slot, b],
                    ring_cov[slot, b])
        newest_cov[s, :, :] = ring_cov[(start[b] + newest[s]) % capacity, b]


@compiled
def imu_taken(stamps, data, counts, newest, previous, seen, change, threshold, weight, used,
              frozen):
    """Which of a step's IMU samples each of B vehicles takes (``used`` (B, N)): those after
    its newest (``newest`` (B,) [ns]) and not frozen. A sample is frozen when it repeats the
    previous one exactly (``previous`` (B, 6), ``seen`` (B,)) although the recent mean change
    between the sensor's samples (``change`` (B,), each sample's largest channel change
    weighed in by ``weight``, repeats left out) exceeds ``threshold`` (ekf.RepeatWatch); the
    watch's arrays move in place, ``frozen`` (B,) says what the last sample considered was."""
    for b in range(len(counts)):
        t = newest[b]
        for j in range(counts[b]):
            if stamps[b, j] <= t:
                continue                # no news: the warning stays what it was
            step = 0.0
            for c in range(6):
                d = abs(data[b, j, c] - previous[b, c])
                if d != d:              # (nan, as numpy's max: the change is unknown)
                    step = d
                    break
                step = max(step, d)
            repeat = step == 0.0
            is_frozen = seen[b] and repeat and change[b] > threshold
            if seen[b] and not repeat:
                change[b] += weight * (step - change[b])
            previous[b, :] = data[b, j]
            seen[b] = True
            used[b, j] = not is_frozen
            frozen[b] = is_frozen
            if not is_frozen:
                t = stamps[b, j]


@compiled
def estimate(p, v, r, bg, cov, rates, held, gyro_noise, lost_accel, lost_angular_accel, state,
             std):
    """The 12-state estimate (x, vx, y, vy, z, vz, roll, its rate, pitch, its rate, yaw, its
    rate) of a filter state, ``held`` [s] after its IMU sample (0 while samples come), with
    the body rates ``rates`` (3,), into ``state`` and ``std`` (12,): the std grown by what the
    unknown accelerations (``lost_accel``, ``lost_angular_accel``) may have done since."""
    roll = math.atan2(r[2, 1], r[2, 2])
    pitch = math.asin(max(-1.0, min(1.0, -r[2, 0])))
    yaw = math.atan2(r[1, 0], r[0, 0])
    cr, sr, cp, tp = math.cos(roll), math.sin(roll), math.cos(pitch), math.tan(pitch)
    q_sr_w_cr = rates[1] * sr + rates[2] * cr
    angles = (roll, pitch, yaw)
    euler_rates = (rates[0] + q_sr_w_cr * tp, rates[1] * cr - rates[2] * sr, q_sr_w_cr / cp)
    bias_var = max(cov[9, 9], cov[10, 10], cov[11, 11])
    rate_std = math.hypot(gyro_noise, math.sqrt(max(bias_var, 0.0)))
    grow_p = grow_v = grow_t = 0.0
    if held > 0.0:
        grow_p = (0.5 * lost_accel * held ** 2) ** 2
        grow_v = (lost_accel * held) ** 2
        grow_t = (0.5 * lost_angular_accel * held ** 2) ** 2
        rate_std = math.hypot(rate_std, lost_angular_accel * held)
    for a in range(3):
        state[2 * a], state[2 * a + 1] = p[a], v[a]
        state[6 + 2 * a], state[7 + 2 * a] = angles[a], euler_rates[a]
        std[2 * a] = np.sqrt(cov[a, a] + grow_p)
        std[2 * a + 1] = np.sqrt(cov[3 + a, 3 + a] + grow_v)
        std[6 + 2 * a] = np.sqrt(cov[6 + a, 6 + a] + grow_t)
        std[7 + 2 * a] = rate_std


@compiled
def estimates(ring_p, ring_v, ring_r, ring_bg, ring_cov, ring_sdat, ring_scnt, slot, held,
              prior_rates, gyro_noise, lost_accel, lost_angular_accel, state, std):
    """``estimate`` of each of B vehicles from its state in ring slot ``slot[b]`` (the ring's
    fields (C, B, ...)), into ``state`` and ``std`` (12, B); its body rates the newest
    sample's gyro less the bias, the prior's ``prior_rates`` (B, 3) before any sample."""
    rates = np.empty(3)
    one_state, one_std = np.empty(12), np.empty(12)
    for b in range(len(slot)):
        c = slot[b]
        n = ring_scnt[c, b]
        for a in range(3):
            rates[a] = (ring_sdat[c, b, n - 1, a] - ring_bg[c, b, a] if n > 0
                        else prior_rates[b, a])
        estimate(ring_p[c, b], ring_v[c, b], ring_r[c, b], ring_bg[c, b], ring_cov[c, b], rates,
                 held[b], gyro_noise, lost_accel, lost_angular_accel, one_state, one_std)
        state[:, b] = one_state
        std[:, b] = one_std


_warmed: set[bool] = set()


def warm(batch: bool) -> None:
    """Compile (or load from the cache) the kernels the scalar filter calls, and with
    ``batch`` the batch's, with the argument types those pass, so that no step of a run
    waits for a compilation (a first one, before the cache exists, takes seconds)."""
    if batch in _warmed:
        return
    i3, i15 = np.eye(3), np.eye(15)
    if batch:
        one = np.zeros(1, dtype=np.int64)
        vec, rot, cov = np.zeros((1, 3)), i3[None].copy(), i15[None].copy()
        phi = np.zeros((1, 9, 15))
        intervals(np.ones((1, 1), dtype=np.int64), np.zeros((1, 1, 6)), one + 1, one, one + 1,
                  vec, vec, rot, vec, vec, cov, -9.8, np.zeros(15), np.zeros(15), vec.copy(),
                  vec.copy(), rot.copy(), phi, cov.copy())
        fuse_each(vec, rot, np.ones(6), vec, vec, rot, vec, vec, cov, vec.copy(), vec.copy(),
                  rot.copy(), vec.copy(), vec.copy(), cov.copy(), np.zeros(1))
        ring = (vec[None], vec[None], rot[None], vec[None], vec[None], cov[None].copy(),
                phi[None])
        carry(*ring, one, one, one, one, np.zeros((1, 15)), cov, cov.copy())
        holds_each(cov, np.zeros(1, dtype=bool))
        errors(vec, vec, rot, vec, vec, vec, vec, rot, vec, vec, np.zeros((1, 15)))
        imu_taken(np.ones((1, 1), dtype=np.int64), np.zeros((1, 1, 6)), one + 1, one,
                  np.zeros((1, 6)), np.zeros(1, dtype=bool), np.zeros(1), 1e-9, 0.1,
                  np.zeros((1, 1), dtype=bool), np.zeros(1, dtype=bool))
        estimates(vec[None], vec[None], rot[None], vec[None], cov[None],
                  np.zeros((1, 1, 1, 6)), np.zeros((1, 1), dtype=np.int64), one, np.zeros(1),
                  vec, 0.0, 0.0, 0.0, np.zeros((12, 1)), np.zeros((12, 1)))
    else:
        v3, out = np.zeros(3), [np.zeros(3), np.zeros(3), np.zeros((3, 3)), np.zeros(3),
                                np.zeros(3), np.zeros((15, 15))]
        interval(np.ones(1, dtype=np.int64), np.zeros((1, 6)), 1, 0, 1, v3, v3, i3, v3, v3,
                 i15, -9.8, np.zeros(15), np.zeros(15), out[0], out[1], out[2],
                 np.eye(15)[:9], out[5])
        fuse(v3, i3, np.ones(6), v3, v3, i3, v3, v3, i15, *out)
        moved(np.eye(15)[:9], np.zeros(15), i15, v3, v3, i3, v3, v3, i15, *out)
        holds(i15)
        error(v3, v3, i3, v3, v3, v3, v3, i3, v3, v3, np.zeros(15))
        estimate(v3, v3, i3, v3, i15, v3, 0.0, 0.0, 0.0, 0.0, np.zeros(12), np.zeros(12))
    _warmed.add(batch)

