"""Numpy ports of the Rust crate's cosine-weighted hemisphere warp (Shirley-Chiu concentric disk,
then Malley's lift), used by the tests and the benchmark.

``cosine_hemisphere`` follows src/warp/sphere.rs and src/warp/disk.rs operation for operation,
including the fdlibm sine/cosine kernel the Rust code uses (``mcverify::math::sin_cos_quarter``),
so it returns the same bits as the Rust warp for the same uniforms. ``cosine_hemisphere_libm``
is the same map written as a numpy user would, with ``np.sin``/``np.cos``; it may differ from the
Rust warp by an ulp. ``cosine_hemisphere_inplace`` is that map as a numpy user who cares about
speed writes it (in-place operators and ``out=``, a handful of buffers instead of a temporary per
operation); it returns the bits ``cosine_hemisphere_libm`` returns. ``cosine_hemisphere_f32``
computes everything in float32, as Mitsuba's vectorised variants and pbrt-v4 do.

``cosine_hemisphere_polar`` ports the crate's other cosine-weighted warp,
``cosine_hemisphere_inversion`` (src/warp/sphere.rs: ``z = sqrt(1 - u1)``, ``phi = 2 pi u2``), with
numpy's sin and cos; ``cosine_hemisphere_polar_f32`` is that map in float32 with ``out=``. It has
no ``np.where``: numpy's select is its costliest operation here (``perf record`` of the benchmark
shows it first in the concentric ports), which makes this the fastest numpy cosine-weighted warp.
"""

import numpy as np

FRAC_PI_4 = np.pi / 4
FRAC_PI_2 = np.pi / 2
FRAC_1_PI = 1 / np.pi
TAU = 2 * np.pi

# fdlibm __kernel_sin / __kernel_cos minimax coefficients on [-pi/4, pi/4].
_S = (-0.16666666666666632, 0.00833333333332249, -0.0001984126982985795,
      2.7557313707070068e-06, -2.5050760253406863e-08, 1.58969099521155e-10)
_C = (0.0416666666666666, -0.001388888888887411, 2.480158728947673e-05,
      -2.7557314351390663e-07, 2.087572321298175e-09, -1.1359647557788195e-11)


def sin_cos_quarter(r):
    """sin and cos of r for |r| <= pi/4, evaluated exactly as the Rust kernel evaluates them."""
    z = r * r
    ps = _S[1] + z * (_S[2] + z * (_S[3] + z * (_S[4] + z * _S[5])))
    s = r + r * z * (_S[0] + z * ps)
    pc = z * (_C[0] + z * (_C[1] + z * (_C[2] + z * (_C[3] + z * (_C[4] + z * _C[5])))))
    hz = 0.5 * z
    w = 1.0 - hz
    c = w + (((1.0 - w) - hz) + z * pc)
    return s, c


def _concentric(u, sincos):
    a = 2.0 * u[:, 0] - 1.0
    b = 2.0 * u[:, 1] - 1.0
    first = np.abs(a) > np.abs(b)
    r = np.where(first, a, b)
    num = np.where(first, b, a)
    with np.errstate(invalid="ignore", divide="ignore"):
        q = np.where(r == 0.0, 0.0, num / r)
    s, c = sincos(FRAC_PI_4 * q)
    cos_t = np.where(first, c, s)
    sin_t = np.where(first, s, c)
    return r * cos_t, r * sin_t


def _lift(x, y):
    z = np.sqrt(np.maximum(1.0 - (x * x + y * y), 0.0))
    return np.stack([x, y, z], axis=1)


def cosine_hemisphere(u):
    """(n, 2) uniforms -> (n, 3) directions, bit for bit the Rust warp."""
    return _lift(*_concentric(u, sin_cos_quarter))


def cosine_hemisphere_libm(u):
    """The same map with numpy's own sin and cos."""
    return _lift(*_concentric(u, lambda t: (np.sin(t), np.cos(t))))


def cosine_hemisphere_inplace(u):
    """``cosine_hemisphere_libm`` with few temporaries: the same operations in the same order,
    so the same bits."""
    n = len(u)
    out = np.empty((n, 3))
    a = np.multiply(u[:, 0], 2.0)
    a -= 1.0
    b = np.multiply(u[:, 1], 2.0)
    b -= 1.0
    first = np.abs(a) > np.abs(b)
    r = np.where(first, a, b)
    q = np.where(first, b, a)
    # r == 0 only where a == b == 0, where q is 0 already.
    np.divide(q, r, out=q, where=r != 0.0)
    q *= FRAC_PI_4
    s = np.sin(q)
    c = np.cos(q, out=q)
    x, y, z = out[:, 0], out[:, 1], out[:, 2]
    np.multiply(r, np.where(first, c, s), out=x)
    np.multiply(r, np.where(first, s, c), out=y)
    np.multiply(x, x, out=s)
    np.multiply(y, y, out=c)
    s += c
    np.subtract(1.0, s, out=s)
    np.maximum(s, 0.0, out=s)
    np.sqrt(s, out=z)
    return out


def cosine_hemisphere_pdf(w):
    """max(z, 0) / pi per steradian."""
    z = w[:, 2]
    return np.where(z >= 0.0, z * FRAC_1_PI, 0.0)


def cosine_hemisphere_inverse(w):
    """Drop z and invert the concentric map."""
    x, y = w[:, 0], w[:, 1]
    r = np.hypot(x, y)
    with np.errstate(invalid="ignore", divide="ignore"):
        xdom = np.abs(x) >= np.abs(y)
        a1 = np.copysign(r, x)
        b1 = a1 * np.arctan(y / x) / FRAC_PI_4
        b2 = np.copysign(r, y)
        a2 = b2 * (FRAC_PI_2 - np.arctan2(y / b2, x / b2)) / FRAC_PI_4
    a = np.where(r == 0.0, 0.0, np.where(xdom, a1, a2))
    b = np.where(r == 0.0, 0.0, np.where(xdom, b1, b2))
    return np.stack([0.5 * (a + 1.0), 0.5 * (b + 1.0)], axis=1)


def cosine_hemisphere_f32(u):
    """The warp computed in float32 throughout (returns float32)."""
    u = np.asarray(u, dtype=np.float32)
    one, two = np.float32(1), np.float32(2)
    a = two * u[:, 0] - one
    b = two * u[:, 1] - one
    first = np.abs(a) > np.abs(b)
    r = np.where(first, a, b)
    num = np.where(first, b, a)
    with np.errstate(invalid="ignore", divide="ignore"):
        q = np.where(r == 0, np.float32(0), num / r)
    t = np.float32(FRAC_PI_4) * q
    s, c = np.sin(t), np.cos(t)
    x = r * np.where(first, c, s)
    y = r * np.where(first, s, c)
    z = np.sqrt(np.maximum(one - (x * x + y * y), np.float32(0)))
    return np.stack([x, y, z], axis=1)


def cosine_hemisphere_pdf_f32(w):
    """The density in float32."""
    z = np.asarray(w, dtype=np.float32)[:, 2]
    return np.where(z >= 0, z * np.float32(FRAC_1_PI), np.float32(0))


def cosine_hemisphere_inverse_f32(w):
    """The inverse in float32."""
    w = np.asarray(w, dtype=np.float32)
    x, y = w[:, 0], w[:, 1]
    r = np.hypot(x, y)
    q4 = np.float32(FRAC_PI_4)
    with np.errstate(invalid="ignore", divide="ignore"):
        xdom = np.abs(x) >= np.abs(y)
        a1 = np.copysign(r, x)
        b1 = a1 * np.arctan(y / x) / q4
        b2 = np.copysign(r, y)
        a2 = b2 * (np.float32(FRAC_PI_2) - np.arctan2(y / b2, x / b2)) / q4
    zero = np.float32(0)
    a = np.where(r == 0, zero, np.where(xdom, a1, a2))
    b = np.where(r == 0, zero, np.where(xdom, b1, b2))
    h = np.float32(0.5)
    return np.stack([h * (a + 1), h * (b + 1)], axis=1)


def cosine_hemisphere_polar(u):
    """(n, 2) uniforms -> (n, 3) directions: z = sqrt(1 - u1), phi = 2 pi u2, in the Rust warp's
    order of operations (r from z, as ``from_z_phi`` computes it)."""
    z = np.sqrt(np.maximum(1.0 - u[:, 0], 0.0))
    r = np.sqrt(np.maximum(1.0 - z * z, 0.0))
    phi = TAU * u[:, 1]
    return np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=1)


def cosine_hemisphere_polar_inverse(w):
    """(x^2 + y^2, phi / 2 pi), phi in [0, 2 pi)."""
    x, y = w[:, 0], w[:, 1]
    phi = np.arctan2(y, x)
    phi[phi < 0.0] += TAU
    return np.stack([x * x + y * y, phi / TAU], axis=1)


def cosine_hemisphere_polar_f32(u):
    """The polar map in float32 with few temporaries (returns float32): r = sqrt(u1) (which
    equals sqrt(1 - z^2)), z = sqrt(1 - u1), phi = 2 pi u2."""
    u = np.asarray(u, dtype=np.float32)
    out = np.empty((len(u), 3), dtype=np.float32)
    r = np.sqrt(u[:, 0])
    phi = np.multiply(u[:, 1], np.float32(TAU))
    np.multiply(r, np.cos(phi), out=out[:, 0])
    np.multiply(r, np.sin(phi, out=phi), out=out[:, 1])
    np.subtract(np.float32(1), u[:, 0], out=r)
    np.sqrt(r, out=out[:, 2])
    return out


def cosine_hemisphere_polar_inverse_f32(w):
    """The inverse in float32."""
    w = np.asarray(w, dtype=np.float32)
    x, y = w[:, 0], w[:, 1]
    phi = np.arctan2(y, x)
    phi[phi < 0] += np.float32(TAU)
    return np.stack([x * x + y * y, phi / np.float32(TAU)], axis=1)
