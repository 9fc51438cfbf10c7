"""mcverify: prove Monte Carlo sampling code right, from numpy.

The exact chi-square test of a warp (a map from the unit square with the density it claims),
the samplers and point-set discrepancies of the Rust crate ``mcverify``, callable with numpy
arrays. The heavy work (binning, exact cell integrals along the declared support, pooling, the
p-value) runs in Rust with the GIL released; your callbacks are called in large batches.

>>> import numpy as np, mcverify
>>> def sample(u):                      # (n, 2) uniforms -> (n, 3) directions
...     ...
>>> result = mcverify.chi2_test(sample, pdf, domain="sphere",
...                             support=mcverify.Support.hemisphere())
>>> result.accepted, result.p_value, result.reason

Functions
---------
chi2_test    the chi-square goodness-of-fit test of a sampler against its claimed density
points       point sets of the Rust samplers (independent, stratified, lhs, cmj, halton, sobol, ...)
discrepancy  centred / wrap-around / mixture / L2-star discrepancy (as ``scipy.stats.qmc``)
warps        the warps registered in the Rust crate's chi-square gate
gate         run that gate (what ``mcverify chi2`` runs)
bsdf_test    the BSDF adapter: sample / eval / pdf checked against each other over incident angles
bsdfs        the BSDF models shipped (and planted) in the Rust crate; rust_bsdf_test runs one
clear_cache  forget the cached expected counts
"""

from __future__ import annotations

import json
import operator
from typing import Any, Callable, Iterable, Optional, Sequence

import numpy as np

from . import _mcverify

__all__ = [
    "BsdfIncident",
    "BsdfResult",
    "Chi2Result",
    "bsdf_test",
    "bsdfs",
    "rust_bsdf_test",
    "GateResult",
    "Support",
    "chi2_test",
    "clear_cache",
    "discrepancy",
    "gate",
    "points",
    "warps",
    "MAX_SAMPLES",
]

#: Most samples of one test (2^40), as in the Rust crate.
MAX_SAMPLES: int = _mcverify.MAX_SAMPLES

_U64_MAX = 2**64 - 1
_U32_MAX = 2**32 - 1


def _int(value: Any, field: str) -> int:
    """``value`` as a Python int, or TypeError naming the field."""
    try:
        return operator.index(value)
    except TypeError:
        raise TypeError(f"{field} must be an integer, not {type(value).__name__}") from None


def _u64(value: Any, field: str, message: Optional[str] = None) -> int:
    v = _int(value, field)
    if v < 0:
        raise ValueError(f"{field} = {v} must be >= 0")
    if v > _U64_MAX:
        raise ValueError(message or f"{field} = {v} is above the limit of 2^64 - 1")
    return v


class Support:
    """Where a claimed density lives, as pieces on which it is smooth.

    The test computes every cell's expected count by cutting the cell exactly along each
    piece's boundary and integrating only smooth functions, so a support that ends inside a
    cell (a hemisphere's horizon, a disk's rim, a triangle's edge) costs no accuracy. Give the
    support whenever you know it; :meth:`whole` (no information) falls back on adaptive cubature,
    which converges slowly across a discontinuity.

    Pieces of one kind combine with ``|`` (or :meth:`union`): ``Support.disk((0, 0), 1) |
    Support.rect((2, 0), (3, 1))``. Every constructor checks its arguments and raises
    ``ValueError`` naming the bad one.

    Sphere (directions, density per steradian): :meth:`sphere`, :meth:`hemisphere`,
    :meth:`cap`, :meth:`band`, :meth:`spherical_polygon`, :meth:`spherical_triangle`,
    :meth:`lat_long` (an environment map's texels).
    Plane (density per unit area): :meth:`rect`, :meth:`grid`, :meth:`polygon`, :meth:`disk`.
    Line (density per unit length): :meth:`intervals`.
    """

    __slots__ = ("kind", "pieces", "_key")

    def __init__(self, kind: str, pieces: Sequence[tuple] = ()):
        pieces = tuple(pieces)
        # Checked by the Rust side, which gives the messages and the cache key.
        self._key = _mcverify.check_support(kind, list(pieces))
        self.kind = kind
        self.pieces = pieces

    # -- sphere ---------------------------------------------------------------------------
    @classmethod
    def sphere(cls) -> "Support":
        """The whole unit sphere."""
        return cls.band(-1.0, 1.0)

    @classmethod
    def hemisphere(cls) -> "Support":
        """The upper hemisphere ``z >= 0``."""
        return cls.band(0.0, 1.0)

    @classmethod
    def cap(cls, cos_max: float) -> "Support":
        """The spherical cap ``z >= cos_max`` about +z."""
        return cls.band(float(cos_max), 1.0)

    @classmethod
    def band(cls, z0: float, z1: float) -> "Support":
        """All directions with ``z0 <= z <= z1`` (``-1 <= z0 < z1 <= 1``)."""
        return cls("sphere", [("band", float(z0), float(z1))])

    @classmethod
    def spherical_polygon(cls, normals: Iterable[Sequence[float]]) -> "Support":
        """The convex spherical polygon ``{w : n_i . w >= 0 for all i}``.

        Each ``n_i`` is the inward normal of one great circle (need not be unit length); two
        normals make a lune, three a spherical triangle.
        """
        ns = [tuple(float(c) for c in n) for n in np.asarray(normals, dtype=float).reshape(-1, 3)]
        return cls("sphere", [("polygon", ns)])

    @classmethod
    def spherical_triangle(cls, a, b, c) -> "Support":
        """The spherical triangle with vertices ``a, b, c`` (directions, either orientation).

        Its inward normals are ``a x b``, ``b x c``, ``c x a``, flipped if the triangle is
        clockwise seen from outside.
        """
        a, b, c = (np.asarray(v, dtype=float) for v in (a, b, c))
        sign = 1.0 if float(np.dot(np.cross(a, b), c)) >= 0.0 else -1.0
        return cls.spherical_polygon([sign * np.cross(a, b), sign * np.cross(b, c), sign * np.cross(c, a)])

    @classmethod
    def lat_long(cls, z_edges: Iterable[float], phi_cells: int) -> "Support":
        """A lat-long grid: the band ``z_edges[0] <= z <= z_edges[-1]`` cut at every z edge into
        rows and into ``phi_cells`` equal azimuth sectors ``[2 pi i / n, 2 pi (i + 1) / n]``, the
        density smooth on each row x sector.

        For an environment map of ``W x H`` texels (row ``j`` covering ``theta`` in
        ``[pi j / H, pi (j + 1) / H]``) the edges are ``cos(pi j / H)`` in ascending order and
        ``phi_cells = W``: every histogram cell is then cut along the texels it overlaps, so the
        map is tested exactly at any resolution. ``z_edges``: strictly ascending, finite, inside
        ``[-1, 1]``, 2 to 2^16 + 1 values; ``phi_cells``: 1 to 2^16.
        """
        zs = [float(z) for z in np.asarray(z_edges, dtype=float).reshape(-1)]
        return cls("sphere", [("lat_long", zs, _int(phi_cells, "phi_cells"))])

    # -- plane ----------------------------------------------------------------------------
    @classmethod
    def rect(cls, min: Sequence[float], max: Sequence[float]) -> "Support":
        """The axis-aligned rectangle ``[min, max]``."""
        return cls("plane", [("rect", _pair(min), _pair(max))])

    @classmethod
    def grid(cls, min: Sequence[float], max: Sequence[float], nx: int, ny: int) -> "Support":
        """The rectangle ``[min, max]`` cut into ``nx x ny`` equal cells, smooth on each (for
        example a piecewise-constant density)."""
        return cls("plane", [("grid", _pair(min), _pair(max), _int(nx, "nx"), _int(ny, "ny"))])

    @classmethod
    def polygon(cls, vertices: Iterable[Sequence[float]]) -> "Support":
        """A convex polygon, vertices in order (either orientation)."""
        vs = [(float(x), float(y)) for x, y in np.asarray(vertices, dtype=float).reshape(-1, 2)]
        return cls("plane", [("polygon", vs)])

    @classmethod
    def disk(cls, center: Sequence[float] = (0.0, 0.0), radius: float = 1.0) -> "Support":
        """A disk. The density times ``r`` must be smooth in polar coordinates about the centre,
        which allows an integrable ``1/r`` singularity there."""
        return cls("plane", [("disk", _pair(center), float(radius))])

    # -- line -----------------------------------------------------------------------------
    @classmethod
    def intervals(cls, intervals: Iterable[Sequence[float]]) -> "Support":
        """Intervals ``[[a, b], ...]`` of the line on each of which the density is smooth."""
        return cls("line", [("interval", float(a), float(b)) for a, b in intervals])

    @classmethod
    def whole(cls) -> "Support":
        """No information: the density is assumed smooth over the whole domain."""
        return cls("whole", [])

    # -- unions ---------------------------------------------------------------------------
    @classmethod
    def union(cls, supports: Iterable["Support"]) -> "Support":
        """The union of supports of one kind (their pieces must not overlap)."""
        supports = list(supports)
        if not supports:
            raise ValueError("Support.union needs at least one support")
        kinds = {s.kind for s in supports}
        if len(kinds) != 1 or "whole" in kinds:
            raise ValueError(
                f"Support.union: supports of one kind (line, plane or sphere) only, got {sorted(kinds)}"
            )
        return cls(supports[0].kind, [p for s in supports for p in s.pieces])

    def __or__(self, other: "Support") -> "Support":
        if not isinstance(other, Support):
            return NotImplemented
        return Support.union([self, other])

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Support) and self._key == other._key

    def __hash__(self) -> int:
        return hash(self._key)

    def __repr__(self) -> str:
        return f"Support({self.kind!r}, {list(self.pieces)!r})"


def _pair(v: Sequence[float]) -> tuple:
    x, y = v
    return (float(x), float(y))


class Chi2Result:
    """The outcome of one chi-square test.

    Attributes are the fields ``mcverify chi2 --json`` writes for each case:

    name : str
        The test's name (with the seed, it keys the random stream).
    accepted : bool
        Whether the claimed density was accepted: every pre-check passed and ``p_value >= alpha``.
    reason : str
        Why it was accepted or rejected (the first failed check, in words).
    p_value, statistic : float or None
        Pearson's statistic and ``P(chi^2_dof >= statistic)``; None when a pre-check failed.
    dof : int or None
        Degrees of freedom (pooled cells - 1).
    samples : int
        Samples drawn.
    alpha : float
        The significance level the p-value was compared to.
    domain : str or dict
        ``"sphere"``, or ``{"plane": {"min": [x, y], "max": [x, y]}}`` / ``{"line": {...}}``.
    resolution : list of int
        Cells ``[nx, ny]`` (sphere: ``[phi, z]``).
    pdf_integral : float or None
        Integral of the claimed density over the domain.
    cells_used, cells_pooled : int
        Cells in the statistic after pooling, and cells merged because their expected count was
        below 5.
    max_inverse_error : float or None
        Largest inverse round-trip error seen (when an inverse was given).
    unconverged_cells : int
        Cells whose expected count may still err by more than 0.1 sqrt(count) after refinement
        (0 when the support is described completely); the reason then says so.
    observed, expected : numpy.ndarray or None
        Observed (uint64) and expected (float64) counts, shape ``(ny, nx)``: rows are ``y`` (``z``
        on the sphere), columns ``x`` (``phi``). None when the test stopped before binning.

    Gate cases (:func:`gate`) also carry ``id``, ``planted``, ``defect`` and ``passed`` (the
    JSON's ``pass``).
    """

    def __init__(self, native: "_mcverify.Outcome"):
        self._native = native
        self._fields = json.loads(native.json())
        for k, v in self._fields.items():
            setattr(self, "passed" if k == "pass" else k, v)
        self.observed = native.observed()
        self.expected = native.expected()

    def to_dict(self) -> dict:
        """The JSON fields as a dict (exactly what ``mcverify chi2 --json`` writes for a case)."""
        return json.loads(json.dumps(self._fields))

    def write_heatmap(self, path) -> None:
        """Write the CLI's heat-map PNG to ``path``: observed counts, expected counts, the
        standardised difference ``(O - E) / sqrt(E)`` and a scatter of the first points.

        Raises ``ValueError`` if the test stopped before binning (nothing to draw) and
        ``OSError`` if the file cannot be written.
        """
        import os

        self._native.write_heatmap(os.fspath(path))

    def __repr__(self) -> str:
        def num(x):
            return "None" if x is None else f"{x:.6g}"

        return (
            f"Chi2Result(name={self.name!r}, accepted={self.accepted}, p_value={num(self.p_value)}, "
            f"statistic={num(self.statistic)}, dof={self.dof}, samples={self.samples}, "
            f"reason={self.reason!r})"
        )


def _resolution(resolution, domain: str):
    if resolution is None:
        return None
    if isinstance(resolution, (int, np.integer)):
        n = _int(resolution, "resolution")
        nx, ny = (n, 1) if domain == "line" else (n, n)
    else:
        try:
            nx, ny = resolution
        except (TypeError, ValueError):
            raise TypeError(f"resolution must be None, an int or (nx, ny), not {resolution!r}") from None
        nx, ny = _int(nx, "resolution"), _int(ny, "resolution")
    if not (0 <= nx <= _U32_MAX and 0 <= ny <= _U32_MAX):
        # The core's words for a bad resolution (it checks the range 1..=4096 itself).
        raise ValueError(f"histogram resolution {nx} x {ny} is invalid: each side must be in 1..=4096")
    return (nx, ny)


def _bounds(bounds, domain: str):
    if bounds is None:
        return None
    b = np.asarray(bounds, dtype=float)
    if domain == "line":
        if b.shape != (2,):
            raise ValueError(f"bounds on the line must be (min, max), got shape {b.shape}")
        return ((float(b[0]), 0.0), (float(b[1]), 1.0))
    if b.shape != (2, 2):
        raise ValueError(f"bounds in the plane must be ((xmin, ymin), (xmax, ymax)), got shape {b.shape}")
    return ((float(b[0, 0]), float(b[0, 1])), (float(b[1, 0]), float(b[1, 1])))


def chi2_test(
    sample: Callable,
    pdf: Callable,
    domain: str = "plane",
    support: Optional[Support] = None,
    bounds=None,
    inverse: Optional[Callable] = None,
    samples: int = 10**6,
    seed: int = 0,
    resolution=None,
    alpha: float = 0.01,
    batch: int = 2**20,
    precision: str = "f64",
    name: Optional[str] = None,
    stream: bool = False,
    raise_errors: bool = False,
    cache: bool = True,
) -> Chi2Result:
    """Test a sampler against the density it claims (Pearson's chi-square, exact cell integrals).

    Draws ``samples`` points, bins them on a grid over the domain, computes every cell's
    expected count as ``samples`` times the integral of ``pdf`` over the cell (cut exactly along
    the pieces of ``support``), pools cells whose expected count is below 5 and accepts iff every
    pre-check passes and the p-value is at least ``alpha``. Pre-checks, each a rejection with its
    reason: points that are NaN, infinite, off the domain or (on the sphere) not of unit length;
    a density that is NaN, negative or zero at a sampled point; an inverse that misses its round
    trip; a density that does not integrate to 1; samples in cells of zero expected count.

    Parameters
    ----------
    sample : callable
        Map form (default): ``sample(u)`` receives an ``(n, 2)`` float64 array of uniforms on
        ``[0, 1)^2`` and returns ``(n, 2)`` points (plane), ``(n, 3)`` unit directions (sphere)
        or ``(n,)`` values (line). Stream form (``stream=True``): ``sample(rng, n)`` receives a
        ``numpy.random.Generator`` and returns ``n`` points, for rejection samplers that draw a
        variable number of uniforms. Any array-like (``__array__``) of float64, float32 (converted
        exactly) or integer dtype is accepted.
    pdf : callable
        ``pdf(x)`` receives ``(m, 2)`` / ``(m, 3)`` points (line: ``(m,)``) and returns ``(m,)``
        densities with respect to area, solid angle or length. It is called for the first
        samples' checks and once per refinement level of the cell integrals (all cells of that
        level in one call), so keep it vectorised.
    domain : {"plane", "sphere", "line"}
        The kind of point. On the sphere the histogram cells are equal-area ``(phi, z)`` cells.
    support : Support, optional
        Where the density is positive and smooth (see :class:`Support`). Default: the whole
        domain, integrated by cubature alone.
    bounds : optional
        Histogram bounds: ``((xmin, ymin), (xmax, ymax))`` in the plane (default
        ``((-1, -1), (1, 1))``), ``(min, max)`` on the line (default ``(0, 1)``); not allowed on
        the sphere.
    inverse : callable, optional
        ``inverse(x)`` receives points as ``pdf`` does and returns ``(m, 2)`` uniforms (line:
        ``(m,)``); its round trip ``inverse(sample(u)) == u`` is checked on the first samples.
    samples : int
        Number of samples N (at most 2^40).
    seed : int
        Master seed. The seed and ``name`` key the random stream: the same pair gives the same
        uniforms, hence the same counts, in every run and from every language.
    resolution : int or (int, int), optional
        Cells ``(nx, ny)`` (sphere: ``(phi, z)``, default ``(101, 50)``; plane ``(50, 50)``;
        line ``64``), each side in 1..=4096.
    alpha : float
        Significance level: a correct sampler is rejected with probability ``alpha``.
    batch : int
        Rows per ``sample`` call in the map form (default 2^20; each call's overhead is then
        amortised over a million points). Up to one call per core runs at once (numpy
        releases the GIL inside its loops). A numpy warp that makes many temporaries often runs
        faster with fewer rows (``batch=2**16``: its temporaries then stay in the CPU's cache;
        see the README's speed table); the results do not depend on it. The stream form is
        called once per chunk of 2^16.
    precision : {"f64", "f32"}
        The precision your code computes in. ``"f32"`` sets floors under the tolerances
        (unit length 1e-5, inverse round trip 1e-3, integral 1e-5) so that correct
        single-precision code is not rejected for rounding alone.
    name : str, optional
        The test's name, shown in the result and keying the stream with ``seed``. Default
        ``"python warp"`` (stable across runs, unlike an object's id).
    stream : bool
        Use the stream form of ``sample`` (see above). The generator's bit generator is
        ``numpy.random.PCG64`` positioned on the harness's keyed stream for that chunk (increment
        0, the Rust crate's ``Pcg64Mcg``).
    raise_errors : bool
        An exception raised inside a callback does not propagate by default: the test is
        rejected with a reason naming the callback and the exception's type and message. With
        ``raise_errors=True`` that exception is re-raised instead. ``KeyboardInterrupt`` (Ctrl-C,
        or raised by a callback) always stops the test within about a second and is re-raised.
    cache : bool
        Reuse the expected counts of an earlier test of the same ``pdf`` object on the same
        support, domain, resolution and name (they do not depend on the seed). Turn off for a
        pdf whose values change between calls.

    Returns
    -------
    Chi2Result
        ``accepted``, ``p_value``, ``reason`` and the other fields of ``mcverify chi2 --json``,
        plus the ``observed`` and ``expected`` histograms.

    Raises
    ------
    ValueError
        For bad settings (unknown domain or precision, samples above 2^40, a bad resolution or
        support, bounds on the sphere), with the Rust crate's messages.
    TypeError
        For arguments of the wrong type (a callback that is not callable, a non-integer count).
    KeyboardInterrupt
        When interrupted.
    """
    if not isinstance(domain, str):
        raise TypeError(f"domain must be a str, not {type(domain).__name__}")
    if support is None:
        support = Support.whole()
    if not isinstance(support, Support):
        raise TypeError(f"support must be a mcverify.Support, not {type(support).__name__}")
    if not isinstance(precision, str):
        raise TypeError(f"precision must be a str, not {type(precision).__name__}")
    limit = f"chi-square config: samples = {samples} is above the limit of 2^40 = {MAX_SAMPLES}"
    samples = _u64(samples, "samples", limit)
    seed = _u64(seed, "seed")
    batch = _int(batch, "batch")
    if batch < 1:
        raise ValueError(f"batch = {batch} must be in 1..=2^26 = {2**26} rows")
    if name is None:
        name = "python warp"
    if not isinstance(name, str):
        raise TypeError(f"name must be a str, not {type(name).__name__}")
    native = _mcverify.chi2_test(
        sample,
        pdf,
        domain,
        support.kind,
        list(support.pieces),
        _bounds(bounds, domain),
        inverse,
        samples,
        seed,
        _resolution(resolution, domain),
        float(alpha),
        batch,
        precision,
        name,
        bool(stream),
        bool(raise_errors),
        bool(cache),
    )
    return Chi2Result(native)


def clear_cache() -> None:
    """Forget the cached expected counts (and release the pdf objects they hold)."""
    _mcverify.clear_cache()


def points(
    sampler: str,
    n: int,
    dims: int,
    seed: int = 0,
    randomize: Optional[str] = None,
    strata: Optional[Sequence[int]] = None,
    replicate: int = 0,
) -> np.ndarray:
    """``n`` points of a Rust sampler in ``[0, 1)^dims``, shape ``(n, dims)``.

    Parameters
    ----------
    sampler : str
        ``independent``, ``naive``, ``grid``, ``stratified``, ``lhs``, ``cmj``, ``halton`` or
        ``sobol``.
    n, dims : int
        Number of points and dimensions (each sampler has its own limits; ``n * dims`` at most
        2^26).
    seed : int
        Seed of the randomisation.
    randomize : str, optional
        Halton: ``none``, ``offset``, ``permute`` (default), ``owen``; Sobol: ``none``, ``xor``,
        ``owen`` (default). Other samplers take none.
    strata : (int, int), optional
        Strata for ``grid``, ``stratified`` and ``cmj`` (default square: ``n`` must be a square).
    replicate : int
        Which independent randomisation of the sampler (pixel ``(replicate, 0)``).

    Raises
    ------
    ValueError
        Unknown sampler or randomisation, or ``n``/``dims`` beyond the sampler's limits (the
        message names the field and the limit).
    """
    st = None if strata is None else (_int(strata[0], "strata"), _int(strata[1], "strata"))
    if st is not None and not all(0 <= s <= _U32_MAX for s in st):
        raise ValueError(f"strata = {st} must be non-negative 32-bit integers")
    rep = _int(replicate, "replicate")
    if not 0 <= rep <= _U32_MAX:
        raise ValueError(f"replicate = {rep} must be in 0..=2^32 - 1")
    return _mcverify.points(
        str(sampler),
        _u64(n, "n"),
        _u64(dims, "dims"),
        _u64(seed, "seed"),
        randomize,
        st,
        rep,
    )


def discrepancy(sample, method: str = "CD") -> float:
    """The discrepancy of a point set, as ``scipy.stats.qmc.discrepancy`` computes it.

    Parameters
    ----------
    sample : array_like, shape (n, d)
        Points in the unit hypercube ``[0, 1]^d``.
    method : {"CD", "WD", "MD", "L2-star"}
        Centred, wrap-around, mixture (all squared, as SciPy returns them) or L2-star (its
        square root, as SciPy returns it).

    Returns
    -------
    float
    """
    x = np.ascontiguousarray(sample, dtype=np.float64)
    if x.ndim != 2:
        raise ValueError(f"sample must be a 2-D array of shape (n, d), got shape {x.shape}")
    return _mcverify.discrepancy(x, str(method))


def warps() -> list:
    """The cases of the Rust crate's chi-square gate: ``[{id, name, planted, defect}]``.

    ``planted`` cases are deliberately wrong densities (the gate must reject them).
    """
    return _mcverify.warps()


class GateResult:
    """The chi-square gate's result: ``alpha``, ``tests``, ``alpha_per_test``, ``failures``,
    ``passed`` and ``cases`` (a list of :class:`Chi2Result` with ``id``, ``planted``, ``defect``
    and ``passed``)."""

    def __init__(self, suite_json: str, cases: list):
        fields = json.loads(suite_json)
        for k, v in fields.items():
            setattr(self, k, v)
        self.cases = [Chi2Result(c) for c in cases]

    def to_dict(self) -> dict:
        """As ``mcverify chi2 --json`` prints it."""
        return {
            "alpha": self.alpha,
            "tests": self.tests,
            "alpha_per_test": self.alpha_per_test,
            "cases": [c.to_dict() for c in self.cases],
            "failures": list(self.failures),
            "passed": self.passed,
        }

    def __repr__(self) -> str:
        return f"GateResult(cases={len(self.cases)}, passed={self.passed}, failures={self.failures!r})"


def gate(
    warps: Sequence[str] = ("*",),
    samples: int = 10**6,
    seed: int = 0,
    alpha: float = 0.01,
    planted: bool = True,
    resolution=None,
) -> GateResult:
    """Run the Rust crate's chi-square gate over the registered warps (``mcverify chi2``).

    ``warps`` are ids, names or globs (see :func:`warps`); ``alpha`` is family-wise (Sidak
    corrected per test over the correct warps); ``planted`` includes the planted bugs, which
    pass when rejected. Not interruptible while it runs (no Python code runs meanwhile).
    """
    if isinstance(warps, str):
        warps = [warps]
    res = None if resolution is None else _resolution(resolution, "plane")
    suite, cases = _mcverify.gate(
        [str(w) for w in warps],
        _u64(samples, "samples"),
        _u64(seed, "seed"),
        float(alpha),
        bool(planted),
        res,
    )
    return GateResult(suite, cases)


# ---------------------------------------------------------------------------------------------
# BSDFs


class BsdfIncident:
    """The verdict at one incident direction of :func:`bsdf_test`.

    Attributes: ``wi`` (the direction, ``[x, y, z]``), ``theta_deg``, ``passed``, ``check``
    (the first failed check's name, as reasons spell it with ``_`` for spaces, or None),
    ``reason``, ``pdf_integral``, ``returned_fraction``, ``chi2`` (the chi-square test's fields
    as a dict, or None), ``furnace`` (``cubature``, ``cubature_error``, ``mean_weight``,
    ``standard_error``, ``weight_range``, or None), ``seconds``; for convenience ``p_value`` and ``statistic``
    (of the chi-square test), ``albedo`` (the furnace's cubature) and ``mean_weight``, each None
    when that step did not run; ``observed`` and ``expected``: the chi-square histograms, shape
    ``(ny, nx)`` over ``(z, phi)``, or None.
    """

    def __init__(self, fields: dict, observed, expected):
        for k, v in fields.items():
            setattr(self, k, v)
        chi2 = fields.get("chi2") or {}
        furnace = fields.get("furnace") or {}
        self.p_value = chi2.get("p_value")
        self.statistic = chi2.get("statistic")
        self.albedo = furnace.get("cubature")
        self.mean_weight = furnace.get("mean_weight")
        self.observed = observed
        self.expected = expected

    def __repr__(self) -> str:
        return f"BsdfIncident(theta_deg={self.theta_deg:.6g}, passed={self.passed}, reason={self.reason!r})"


class BsdfResult:
    """The outcome of :func:`bsdf_test`: ``name``, ``accepted`` (every direction passed; also
    ``passed``), ``check`` and ``reason`` (the first failing direction's, or a summary),
    ``alpha`` (each statistical test's level), ``family_alpha``, ``tests`` and ``incident`` (a
    list of :class:`BsdfIncident`, in sweep order)."""

    def __init__(self, native: "_mcverify.BsdfOutcome"):
        self._native = native
        self._fields = json.loads(native.json())
        for k, v in self._fields.items():
            if k != "incident":
                setattr(self, k, v)
        self.accepted = self._fields["passed"]
        self.incident = [
            BsdfIncident(f, native.observed(k), native.expected(k))
            for k, f in enumerate(self._fields["incident"])
        ]

    def to_dict(self) -> dict:
        """All fields as a dict (the Rust crate's ``BsdfOutcome`` serialised)."""
        return json.loads(json.dumps(self._fields))

    def write_heatmap(self, path, incident: int = 0) -> None:
        """Write the CLI's heat-map PNG of the chi-square test at direction ``incident``
        (observed, expected, standardised difference). ``ValueError`` if that direction
        stopped before its chi-square test, ``IndexError`` for a direction that does not exist."""
        import os

        self._native.write_heatmap(os.fspath(path), _int(incident, "incident"))

    def __repr__(self) -> str:
        return f"BsdfResult(name={self.name!r}, accepted={self.accepted}, reason={self.reason!r})"


class _ShapeError(ValueError):
    """A callback returned arrays of the wrong shape (re-raised as ValueError)."""


def _array(x, what: str, shape: tuple, fail) -> np.ndarray:
    try:
        a = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError) as e:
        fail(f"{what} cannot be read as a float64 array of shape {shape}: {e}")
    if a.shape != shape:
        fail(f"{what} has shape {a.shape}, expected {shape}")
    return a


def bsdf_test(
    sample: Callable,
    eval: Callable,
    pdf: Callable,
    *,
    lobes: str = "reflection",
    reciprocal: bool = True,
    lossless: bool = False,
    ior=None,
    incident: Optional[Sequence[float]] = None,
    samples: int = 10**6,
    checks: int = 10**5,
    seed: int = 0,
    alpha: float = 0.01,
    name: Optional[str] = None,
    batch: int = 2**16,
    raise_errors: bool = False,
) -> BsdfResult:
    """Test a BSDF's ``sample``, ``eval`` and ``pdf`` against each other, as the Rust crate's
    BSDF adapter tests its own models (same checks, same reasons, same numbers).

    Conventions: the local shading frame, z = the normal; ``wi`` and ``wo`` both point away
    from the surface; reflection keeps the side of ``wi``, transmission changes it; ``eval`` is
    ``f(wi, wo)`` without the cosine; ``pdf`` is w.r.t. solid angle; a sample's ``weight`` is
    ``eval(wi, wo) |wo_z| / pdf``.

    At each incident direction, in order (the reason names the first that fails): ``input``;
    on the first ``checks`` samples ``sample`` (finite unit ``wo`` on a side the model
    scatters to, pdf > 0, finite weight), ``values``, ``sample pdf`` (equals ``pdf(wi, wo)``),
    ``weight`` (equals ``eval |cos| / pdf``), ``reciprocity`` (when ``reciprocal``); on a
    fixed grid of ``wo`` ``reachability`` (``eval > 0`` implies ``pdf > 0``) and ``support``;
    ``normalisation`` (the pdf integrates to at most 1); ``distribution`` (the returned
    fraction, then the exact chi-square test of ``samples`` returned directions); ``furnace``
    (the albedo at most 1, 1 if ``lossless``, and the mean weight equal to it).

    Parameters
    ----------
    sample : callable
        ``sample(wi, u)``: ``wi`` an ``(n, 3)`` array, ``u`` ``(n, 3)`` uniforms (``u[:, 0]``
        picks the lobe, ``u[:, 1:]`` the direction in it); returns ``(wo, pdf, weight)`` with
        shapes ``(n, 3)``, ``(n,)``, ``(n,)``, or ``(wo, pdf, weight, valid)`` with a boolean
        ``(n,)`` array, False where no direction is returned (the rows' other values are then
        ignored).
    eval, pdf : callable
        ``eval(wi, wo)`` and ``pdf(wi, wo)``: two ``(n, 3)`` arrays, return ``(n,)``.
    lobes : {"reflection", "transmission", "both"}
    reciprocal, lossless : bool
        What the model claims (reciprocity is checked when True; a lossless model's albedo
        must be 1).
    ior : None, float or (float, float)
        Index of refraction above and below the surface (a float: 1 above, that below; None:
        1 on both sides); used by the generalised reciprocity check.
    incident : sequence of float, optional
        Polar angles of ``wi`` in degrees (azimuth 1 rad; above 90 is from below). Default:
        0, 45, 80, and for a model with transmission 180, 135, 100 too.
    samples, checks : int
        Returned samples per direction in the chi-square test, and samples through the
        pointwise checks (at most 2 * 10^7 each).
    seed : int
        Master seed: with ``name`` and ``wi`` it keys the uniforms, so the same model under the
        name of a Rust model gets that model's numbers.
    alpha : float
        Family-wise false-alarm rate of the sweep (Sidak-corrected over its 3 statistical tests
        per direction).
    name : str, optional
        Default ``"python bsdf"``.
    batch : int
        Most rows per callback call (default 2^16).
    raise_errors : bool
        An exception raised inside a callback rejects the test with a reason naming the
        callback and the exception (the ``callback`` check); with True it is re-raised instead.

    Returns
    -------
    BsdfResult

    Raises
    ------
    ValueError
        Bad settings, or a callback that returned arrays of the wrong shape (the message gives
        both shapes).
    TypeError
        A callback that is not callable, a count that is not an integer.
    """
    for what, f in (("sample", sample), ("eval", eval), ("pdf", pdf)):
        if not callable(f):
            raise TypeError(f"{what} must be callable, not {type(f).__name__}")
    if not isinstance(lobes, str):
        raise TypeError(f"lobes must be a str, not {type(lobes).__name__}")
    if ior is None:
        sides = None
    elif isinstance(ior, (int, float, np.floating, np.integer)):
        sides = (1.0, float(ior))
    else:
        try:
            above, below = ior
        except (TypeError, ValueError):
            raise TypeError(f"ior must be None, a float or (above, below), not {ior!r}") from None
        sides = (float(above), float(below))
    angles = None if incident is None else [float(t) for t in np.atleast_1d(incident)]
    if name is None:
        name = "python bsdf"
    if not isinstance(name, str):
        raise TypeError(f"name must be a str, not {type(name).__name__}")
    batch = _int(batch, "batch")
    if batch < 1:
        raise ValueError(f"batch = {batch} must be in 1..=2^24 = {2**24} rows")
    shape_errors: list = []

    def fail(msg):
        shape_errors.append(msg)
        raise _ShapeError(msg)

    def sample_rows(rows):
        n = rows.shape[0]
        ret = sample(rows[:, :3], rows[:, 3:])
        if not isinstance(ret, (tuple, list)) or len(ret) not in (3, 4):
            fail(
                "sample must return (wo, pdf, weight) or (wo, pdf, weight, valid), "
                f"not {type(ret).__name__}" + (f" of length {len(ret)}" if isinstance(ret, (tuple, list)) else "")
            )
        out = np.empty((n, 6))
        out[:, :3] = _array(ret[0], "sample's wo", (n, 3), fail)
        out[:, 3] = _array(ret[1], "sample's pdf", (n,), fail)
        out[:, 4] = _array(ret[2], "sample's weight", (n,), fail)
        if len(ret) == 4:
            valid = np.asarray(ret[3])
            if valid.shape != (n,):
                fail(f"sample's valid has shape {valid.shape}, expected ({n},)")
            out[:, 5] = valid.astype(bool)
        else:
            out[:, 5] = 1.0
        return out

    def pair(f, what):
        def rows_fn(rows):
            n = rows.shape[0]
            return _array(f(rows[:, :3], rows[:, 3:]), f"{what}'s result", (n,), fail)

        return rows_fn

    native = _mcverify.bsdf_test(
        sample_rows,
        pair(eval, "eval"),
        pair(pdf, "pdf"),
        lobes,
        bool(reciprocal),
        bool(lossless),
        sides,
        angles,
        _u64(samples, "samples"),
        _u64(checks, "checks"),
        _u64(seed, "seed"),
        float(alpha),
        name,
        batch,
        bool(raise_errors),
    )
    if shape_errors:
        raise ValueError(shape_errors[0])
    return BsdfResult(native)


def bsdfs() -> list:
    """The Rust crate's BSDF models: ``[{name, planted, defect, check, lobes}]`` (``planted``
    models are deliberately wrong; ``check`` names the check that must reject them)."""
    return _mcverify.bsdfs()


def rust_bsdf_test(
    name: str,
    *,
    incident: Optional[Sequence[float]] = None,
    samples: int = 10**6,
    checks: int = 10**5,
    seed: int = 0,
    alpha: float = 0.01,
) -> BsdfResult:
    """The Rust adapter's test of the model ``name`` (see :func:`bsdfs`), with the settings of
    :func:`bsdf_test`: what a port of that model tested from Python is compared with."""
    angles = None if incident is None else [float(t) for t in np.atleast_1d(incident)]
    return BsdfResult(
        _mcverify.rust_bsdf_test(
            str(name), angles, _u64(samples, "samples"), _u64(checks, "checks"), _u64(seed, "seed"), float(alpha)
        )
    )
