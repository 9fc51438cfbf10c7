/*
 * mcverify.h -- the C API of mcverify: the chi-square test of a warp (a map from uniform
 * points to the line, the plane or the unit sphere, with the density it claims), with exact
 * cell probabilities along the declared support, the pre-checks (NaN or out-of-domain samples,
 * negative or zero densities, the density's integral, the inverse's round trip), the reason
 * for every verdict, and keyed reproducible random streams.
 *
 * C99; usable from C++ (the declarations are wrapped in extern "C"). Link with -lmcverify
 * (libmcverify.so, or libmcverify.a plus -lpthread -ldl -lm -lrt -lutil -lgcc_s).
 *
 * A test in five calls:
 *
 *     mcv_config *cfg;  mcv_support *sup;  mcv_outcome *out;
 *     mcv_config_new(&cfg);                   // 10^6 samples, seed 0, alpha 0.01
 *     mcv_support_new(MCV_SPHERE, &sup);
 *     mcv_support_add_hemisphere(sup);        // where the density is positive
 *     mcv_warp w = MCV_WARP_INIT;             // all NULL, struct_size = sizeof(mcv_warp)
 *     w.name = "my_cosine";  w.sample = my_sample;  w.pdf = my_pdf;  w.inverse = my_inverse;
 *     if (mcv_test_warp(cfg, sup, &w, &out) != MCV_OK) fprintf(stderr, "%s\n", mcv_last_error());
 *     int ok;  const char *why;
 *     mcv_outcome_accepted(out, &ok);  mcv_outcome_reason(out, &why);
 *     mcv_outcome_free(out);  mcv_support_free(sup);  mcv_config_free(cfg);
 *
 * STATUS CODES. Every function returns an int status (MCV_OK or an MCV_ERR_* code) and gives
 * its results through out-pointers, except: mcv_version and mcv_last_error (strings), the
 * mcv_*_free functions (void; NULL is allowed), and mcv_rng_next_u64 / mcv_rng_uniform (the
 * draws themselves). After a failed call, mcv_last_error() names the function, the argument and
 * the limit, with the same words the Rust library and the CLI use, e.g.
 *   "mcv_config_set_samples: chi-square config: samples = 2000000000000 is above the limit of
 *    2^40 = 1099511627776".
 * A test that runs to its end returns MCV_OK whatever its verdict: a rejected warp is an
 * outcome with accepted = 0 and a reason, not an error.
 *
 * PANICS AND EXCEPTIONS. No Rust panic unwinds into C: every entry point catches them and
 * returns MCV_ERR_PANIC with the panic's message (a bug in mcverify; please report it). The
 * library never aborts the process on bad input. In the other direction, NOTHING MAY UNWIND OUT
 * OF A CALLBACK: a C++ exception (or longjmp) crossing the library's frames is undefined
 * behaviour. C++ callers wrap each callback's body in try { ... } catch (...) { return code; }.
 *
 * THREADS. Callbacks MAY RUN ON SEVERAL THREADS AT ONCE by default: the test calls them from
 * rayon's worker threads (all cores, or RAYON_NUM_THREADS), each call on its own disjoint
 * batch, so they must be reentrant and whatever `user` points to must tolerate concurrent use.
 * mcv_config_set_threads(cfg, 1) forbids that: the callbacks then run one at a time, all on one
 * thread the library starts for the test (not the calling thread). Handles are not locked: a
 * config, support or outcome may be read by several threads at once (e.g. two threads each
 * running mcv_test_warp with the same config and support), but must not be modified or freed
 * while another thread uses it. mcv_last_error is per thread.
 *
 * ABI. The library checks that its caller was compiled against a matching header: mcv_warp, the
 * one struct the caller fills, starts with struct_size = sizeof(mcv_warp) (MCV_WARP_INIT sets it),
 * and mcv_test_warp refuses a struct of another size (MCV_ERR_INVALID, naming both sizes) instead
 * of misreading its fields. MCV_ABI_VERSION is the header's ABI version, mcv_abi_version() the
 * library's; they differ when the program was built against another version of mcverify.h.
 *
 * NUMBERS. The same seed, N and warp name give the same histogram, statistic and p-value on any
 * thread count, and the same as the Rust crate's test of the same warp: sample i's uniforms
 * depend on (seed, name, i) alone.
 */
#ifndef MCVERIFY_H
#define MCVERIFY_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* ---- Status codes -------------------------------------------------------------------------- */

/** Success. */
#define MCV_OK 0
/** A required pointer argument was NULL. */
#define MCV_ERR_NULL 1
/** An argument is out of range or of the wrong kind (mcv_last_error names it and its limit). */
#define MCV_ERR_INVALID 2
/** A bug in mcverify: a Rust panic was caught at the boundary (the message is the panic's). */
#define MCV_ERR_PANIC 3

/** The message of the last failed call on the calling thread, or "" after a successful one.
 *  Never NULL; valid until the next mcv_* call on this thread. */
const char *mcv_last_error(void);

/** The library's version, e.g. "0.1.0" (a static string). */
const char *mcv_version(void);

/** The version of the C ABI this header declares: raised whenever mcv_warp's layout or a
 *  function's signature changes incompatibly. */
#define MCV_ABI_VERSION 1

/** The ABI version the library was built with; equal to MCV_ABI_VERSION when header and library
 *  match (e.g. `if (mcv_abi_version() != MCV_ABI_VERSION) abort();` at start-up). */
int mcv_abi_version(void);

/* ---- Config: the settings of one test --------------------------------------------------------
 * Each setter checks its value at once and leaves the config unchanged when it is bad. */

/** Opaque test settings. */
typedef struct mcv_config mcv_config;

/** Double precision (the default). */
#define MCV_F64 0
/** Single precision: floors under the tolerances (unit length 1e-5, inverse round trip 1e-3,
 *  integral 1e-5) so that correct float code is not rejected for rounding alone. Use it with the
 *  float callbacks (sample_f, pdf_f, inverse_f,
 *  sample_stream_f) or any code that computes in float. */
#define MCV_F32 1

/** New config in *out: 10^6 samples, seed 0, the domain's default resolution (line 64, plane
 *  50 x 50, sphere 101 x 50: about that many cells of equal probability under the claimed
 *  density inside the support's box, the resolution rule of every test, plus one empty cell on
 *  each side of the box that the support leaves out), alpha 0.01, MCV_F64, batches of 65536
 *  rows, threads 0. */
int mcv_config_new(mcv_config **out);
/** Free a config (NULL does nothing). */
void mcv_config_free(mcv_config *cfg);
/** Number of samples N, at most 2^40. */
int mcv_config_set_samples(mcv_config *cfg, uint64_t samples);
/** Master seed; the random stream is keyed by (seed, warp name). */
int mcv_config_set_seed(mcv_config *cfg, uint64_t seed);
/** Histogram cells nx x ny (sphere: phi x z; line: ny = 1), each in 1..=4096; 0 x 0 restores
 *  the domain's default. */
int mcv_config_set_resolution(mcv_config *cfg, uint32_t nx, uint32_t ny);
/** Significance level in [0, 1]: a correct warp is rejected with this probability. */
int mcv_config_set_alpha(mcv_config *cfg, double alpha);
/** MCV_F64 or MCV_F32: the precision the code under test computes in. */
int mcv_config_set_precision(mcv_config *cfg, int precision);
/** Rows per callback call, in 1..=2^24 (default 65536). Larger batches amortise a costly call
 *  (an interpreter, a GPU launch); smaller ones spread a small test over more threads. */
int mcv_config_set_batch(mcv_config *cfg, size_t batch);
/** Threads that may call the callbacks: 0 (default) rayon's global pool, n in 1..=1024 a pool of
 *  n threads started for each test; 1 = the callbacks never run concurrently. */
int mcv_config_set_threads(mcv_config *cfg, uint32_t threads);
/** The bias budget: largest allowed |integral of pdf - 1| over the domain (default 1e-6; a
 *  number >= 0). The test applies the largest of this, the precision's floor (1e-5 under
 *  MCV_F32) and the cubature's own error bound for the total. */
int mcv_config_set_integral_tolerance(mcv_config *cfg, double tolerance);
/** Largest allowed inverse round-trip error |u - inverse(sample(u))|, max norm (default 1e-6; a
 *  number >= 0). Under MCV_F32 the larger of this and the precision's floor (1e-3) applies. */
int mcv_config_set_inverse_tolerance(mcv_config *cfg, double tolerance);
/** Cells whose expected count is below this are pooled before the statistic (default 5; a
 *  number >= 0). */
int mcv_config_set_min_expected(mcv_config *cfg, double min_expected);
/** How many of the first samples have their density checked for NaN, negative or zero values,
 *  at most 2^24 (default 4096; 0 skips the check). */
int mcv_config_set_pdf_checks(mcv_config *cfg, uint64_t checks);
/** How many of the first samples have their inverse round trip checked, at most 2^24 (default
 *  4096; 0 skips the check). */
int mcv_config_set_inverse_checks(mcv_config *cfg, uint64_t checks);
/** How many of the first samples of a warp with an inverse have the pointwise Jacobian check
 *  pdf(T(u)) |det DT(u)| = 1, at most 2^24 (default 2048; 0 skips the check). */
int mcv_config_set_jacobian_checks(mcv_config *cfg, uint64_t checks);

/* ---- Support: the domain, its bounds, and where the density lives ----------------------------
 * Pieces must be disjoint and the density smooth inside each; the cell probabilities are then
 * exact where a piece's boundary cuts a cell. A support without pieces means "smooth over the
 * whole domain" (adaptive cubature alone, which converges slowly across a discontinuity: declare
 * the support whenever you can). Adding a piece of another kind than the domain is an error. */

/** Opaque domain + bounds + support pieces. */
typedef struct mcv_support mcv_support;

/** Points on an interval of the real line: densities per unit length. */
#define MCV_LINE 0
/** Points of the plane: densities per unit area. */
#define MCV_PLANE 1
/** Unit directions (x, y, z): densities per steradian. */
#define MCV_SPHERE 2

/** New support in *out on `domain` (MCV_LINE, MCV_PLANE or MCV_SPHERE), no pieces, default
 *  bounds ([0, 1] on a line, [-1, 1]^2 in the plane; the sphere has none). */
int mcv_support_new(int domain, mcv_support **out);
/** Free a support (NULL does nothing). */
void mcv_support_free(mcv_support *s);
/** The histogram's bounds: [xmin, xmax] x [ymin, ymax] in the plane, [xmin, xmax] on a line
 *  (ymin, ymax ignored). Samples outside reject the test. Not for the sphere. */
int mcv_support_set_bounds(mcv_support *s, double xmin, double ymin, double xmax, double ymax);
/** Line: the interval [a, b], a < b. */
int mcv_support_add_interval(mcv_support *s, double a, double b);
/** Plane: the rectangle [x0, x1] x [y0, y1]. */
int mcv_support_add_rect(mcv_support *s, double x0, double y0, double x1, double y1);
/** Plane: the rectangle [x0, x1] x [y0, y1] cut into nx x ny equal cells (1..=65536 each), the
 *  density smooth on each cell (e.g. piecewise constant on an image's pixels). */
int mcv_support_add_grid(mcv_support *s, double x0, double y0, double x1, double y1, uint32_t nx,
                         uint32_t ny);
/** Plane: the convex polygon of n >= 3 vertices xy[0..2n) (x, y pairs in order, either
 *  orientation; copied). */
int mcv_support_add_polygon(mcv_support *s, const double *xy, size_t n);
/** Plane: the disk of centre (cx, cy) and radius r > 0 (density * distance to the centre
 *  smooth in polar coordinates: a 1/r singularity at the centre is allowed). */
int mcv_support_add_disk(mcv_support *s, double cx, double cy, double r);
/** Sphere: the band z0 <= z <= z1, -1 <= z0 < z1 <= 1. */
int mcv_support_add_band(mcv_support *s, double z0, double z1);
/** Sphere: the cap z >= cos_max about +z. */
int mcv_support_add_cap(mcv_support *s, double cos_max);
/** Sphere: the upper hemisphere z >= 0. */
int mcv_support_add_hemisphere(mcv_support *s);
/** Sphere: the whole sphere. */
int mcv_support_add_sphere(mcv_support *s);
/** Sphere: the convex spherical polygon {w : n_i . w >= 0 for all i} of n >= 1 inward
 *  great-circle normals normals[0..3n) (x, y, z triples, not zero, any length; copied): 3 for
 *  a spherical triangle, 2 for a lune. */
int mcv_support_add_spherical_polygon(mcv_support *s, const double *normals, size_t n);
/** Sphere: a lat-long grid, the band z_edges[0] <= z <= z_edges[n-1] cut at every z edge into
 *  rows and into phi_cells equal azimuth sectors [2 pi i / phi_cells, 2 pi (i+1) / phi_cells],
 *  the density smooth on each row x sector. For an environment map of W x H texels (row j
 *  covering theta in [pi j / H, pi (j+1) / H]): z_edges[k] = cos(pi (H - k) / H), k = 0..=H
 *  (ascending), phi_cells = W; every histogram cell is then cut along the texels it overlaps, so
 *  any resolution is exact. z_edges: n = 2..=65537 doubles, finite, strictly ascending, inside
 *  [-1, 1] (copied); phi_cells: 1..=65536. */
int mcv_support_add_lat_long(mcv_support *s, const double *z_edges, size_t n, uint32_t phi_cells);

/* ---- The warp and its random stream ------------------------------------------------------- */

/** The random stream of one chunk of samples, lent to a sample_stream callback for one call
 *  (do not keep it, do not share it with other threads). */
typedef struct mcv_rng mcv_rng;

/** The next 64 random bits (0 if rng is NULL). */
uint64_t mcv_rng_next_u64(mcv_rng *rng);
/** A double uniform on [0, 1): the next 64 bits' top 53 bits times 2^-53 (NaN if rng is NULL). */
double mcv_rng_uniform(mcv_rng *rng);
/** A float uniform on [0, 1): the next 64 bits' top 24 bits times 2^-24, never 1.0f (a double
 *  uniform rounded to float can be); NaN if rng is NULL. One draw of the stream, like
 *  mcv_rng_uniform. */
float mcv_rng_uniform_f(mcv_rng *rng);
/** Fill out[0..n) with uniforms, as n calls of mcv_rng_uniform would. */
int mcv_rng_fill_uniform(mcv_rng *rng, double *out, size_t n);
/** The stream's current 128-bit state as two halves, for code running its own PCG-64 (a port
 *  from numpy): each step multiplies the state by 0x2360ED051FC65DA44385DF649FCCF645 mod 2^128
 *  and outputs the XSL-RR of the new state, i.e. numpy's PCG64 with increment 0. */
int mcv_rng_state(const mcv_rng *rng, uint64_t *hi, uint64_t *lo);

/** A batch callback: read n rows at `in`, write n rows at `out`, return 0 on success. Any other
 *  value stops the test, rejected, with the reason
 *    the <callback> callback of warp "<name>" returned error code <value>.
 *  `out` is zero-filled on entry. Never let an exception or longjmp leave a callback. */
typedef int (*mcv_map_fn)(const double *in, size_t n, double *out, void *user);
/** The same on float rows (the library converts; a uniform is rounded to a float below 1). */
typedef int (*mcv_map_f_fn)(const float *in, size_t n, float *out, void *user);
/** A sampler that draws its own uniforms (rejection sampling): write n point rows at `out`,
 *  drawing from `rng` (the test's keyed stream for this chunk of samples). */
typedef int (*mcv_stream_fn)(mcv_rng *rng, size_t n, double *out, void *user);
/** The same writing float point rows (widened to double by the library, exactly). */
typedef int (*mcv_stream_f_fn)(mcv_rng *rng, size_t n, float *out, void *user);

/** A warp as callbacks on batches of rows. Initialise it with MCV_WARP_INIT (every callback
 *  NULL, struct_size set) and set what you have.
 *  Let dim be 1 on a line, 2 in the plane, 3 on the sphere. Rows are row-major:
 *  - a sampler maps rows of 2 uniforms in [0, 1) to point rows of dim coordinates (a line
 *    warp gets 2 uniforms per row too and may ignore the second);
 *  - the density maps point rows to one value per row, in the measure of the domain;
 *  - the inverse maps point rows back to rows of 2 uniforms (line: 1).
 *  Set exactly one sampler (sample, sample_f, sample_stream or sample_stream_f), exactly one
 *  density (pdf or pdf_f), and at most one inverse (inverse or inverse_f; not with a stream
 *  sampler). Variants may be mixed (e.g. sample_f with pdf). The float variants are meant for
 *  float code: set the config's precision to MCV_F32 with them.
 *  Any change of this layout comes with a new MCV_ABI_VERSION (and a new sizeof). */
typedef struct mcv_warp {
    /** sizeof(mcv_warp) of the header the caller was compiled with (MCV_WARP_INIT sets it):
     *  mcv_test_warp refuses any other value, so a program built against another version of
     *  this header gets an error instead of misread fields. */
    size_t struct_size;
    /** The warp's name (UTF-8, not NULL): keys the random stream with the seed, and names the
     *  warp in reasons. */
    const char *name;
    /** Passed unchanged to every callback. */
    void *user;
    mcv_map_fn sample;
    mcv_map_fn pdf;
    /** Optional: its round trip inverse(sample(u)) = u is checked on the first samples. */
    mcv_map_fn inverse;
    mcv_map_f_fn sample_f;
    mcv_map_f_fn pdf_f;
    mcv_map_f_fn inverse_f;
    mcv_stream_fn sample_stream;
    mcv_stream_f_fn sample_stream_f;
} mcv_warp;

/** An mcv_warp with every field NULL and struct_size = sizeof(mcv_warp). */
static inline mcv_warp mcv_warp_init(void) {
#ifdef __cplusplus
    mcv_warp w = {};
#else
    mcv_warp w = {0};
#endif
    w.struct_size = sizeof(mcv_warp);
    return w;
}

/** Initialiser of an mcv_warp (`mcv_warp w = MCV_WARP_INIT;`): see mcv_warp_init. */
#define MCV_WARP_INIT mcv_warp_init()

/* ---- The test and its outcome ------------------------------------------------------------ */

/** Opaque test outcome. */
typedef struct mcv_outcome mcv_outcome;

/** Run the chi-square test of `warp` with `config` on the domain and support `support`. On
 *  MCV_OK *out holds the outcome (accepted or rejected, with its reason; free it with
 *  mcv_outcome_free). On an error (a NULL pointer, a warp->struct_size other than this
 *  library's sizeof(mcv_warp), a malformed warp struct, a resolution or setting the domain
 *  refuses) *out is NULL, mcv_last_error says why, and no callback ran. */
int mcv_test_warp(const mcv_config *config, const mcv_support *support, const mcv_warp *warp,
                  mcv_outcome **out);
/** Free an outcome and the strings and arrays it lent (NULL does nothing). */
void mcv_outcome_free(mcv_outcome *o);
/** *out = 1 if the test accepted the claimed density, 0 if it rejected it. */
int mcv_outcome_accepted(const mcv_outcome *o, int *out);
/** The p-value P(chi^2_dof >= statistic); NaN when the test stopped before it. */
int mcv_outcome_p_value(const mcv_outcome *o, double *out);
/** Pearson's statistic; NaN when the test stopped before it. */
int mcv_outcome_statistic(const mcv_outcome *o, double *out);
/** Degrees of freedom (cells after pooling - 1); -1 when the test stopped before it. */
int mcv_outcome_dof(const mcv_outcome *o, int64_t *out);
/** Samples drawn (the configured N). */
int mcv_outcome_samples(const mcv_outcome *o, uint64_t *out);
/** The claimed density's integral over the domain (1 if normalised); NaN when not computed. */
int mcv_outcome_pdf_integral(const mcv_outcome *o, double *out);
/** The largest inverse round-trip error seen (max norm); NaN without an inverse. */
int mcv_outcome_max_inverse_error(const mcv_outcome *o, double *out);
/** Why the test accepted or rejected it (the first failed check); valid until the outcome is
 *  freed. */
int mcv_outcome_reason(const mcv_outcome *o, const char **out);
/** The warp's name; valid until the outcome is freed. */
int mcv_outcome_name(const mcv_outcome *o, const char **out);
/** The outcome as a JSON object with the fields `mcverify chi2 --json` gives each case (name,
 *  accepted, p_value, statistic, dof, samples, reason, pdf_integral, ...); valid until the
 *  outcome is freed. */
int mcv_outcome_json(const mcv_outcome *o, const char **out);
/** The histogram: nx x ny cells, row-major (cell (ix, iy) at iy * nx + ix; on the sphere x is
 *  phi in [0, 2 pi), y is z in [-1, 1]), observed and expected counts; valid until the outcome
 *  is freed. A test rejected before binning has none: 0 x 0 and NULL arrays (still MCV_OK). */
int mcv_outcome_histogram(const mcv_outcome *o, uint32_t *nx, uint32_t *ny,
                          const uint64_t **observed, const double **expected);

/* ---- BSDFs ------------------------------------------------------------------------------- */

/* A BSDF in the local shading frame (z = the shading normal; wi and wo both point away from the
 * surface; reflection keeps the side of wi, transmission changes it), tested by the Rust crate's
 * BSDF adapter: at each incident direction the pointwise checks on the first `checks` samples
 * (wo a finite unit direction on a side the model scatters to, its pdf > 0 and weight finite;
 * the sample's pdf equals pdf(wi, wo); its weight equals eval(wi, wo) |wo.z| / pdf; reciprocity
 * for a reciprocal model), the same on a fixed grid of wo plus reachability (eval > 0 implies
 * pdf > 0), the normalisation (pdf integrates to at most 1), the returned fraction and the exact
 * chi-square test of `samples` returned directions against pdf, and the white furnace (albedo
 * at most 1, 1 for a lossless model, equal to the mean weight). The outcome equals the Rust
 * adapter's for a Rust model computing the same values.
 *
 * THREADS: unlike a warp's, a BSDF's callbacks are called ONE AT A TIME, from the thread that
 * called mcv_test_bsdf (the rows are evaluated in batches and replayed into the checks), so they
 * need not be reentrant. */

/** Scatters to the side of wi. */
#define MCV_LOBE_REFLECTION 1
/** Scatters to the other side. */
#define MCV_LOBE_TRANSMISSION 2

/** The sampler: n rows of 6 doubles at `in` (wi.x, wi.y, wi.z, u_lobe, u1, u2; the uniforms in
 *  [0, 1), u_lobe choosing the lobe); writes n rows of 5 doubles at `out` (wo.x, wo.y, wo.z,
 *  pdf, weight) and n flags at `valid` (1: a direction was returned, 0: none, the row's values
 *  then ignored). weight = eval(wi, wo) |wo.z| / pdf. Return 0, or an error code that ends the
 *  test at that direction with the reason
 *    the sample callback of BSDF "<name>" returned error code <value>. */
typedef int (*mcv_bsdf_sample_fn)(const double *in, size_t n, double *out, int *valid,
                                  void *user);
/** eval or pdf: n rows of 6 doubles (wi, wo) at `in`, n values at `out` (eval: f(wi, wo)
 *  without the cosine; pdf: the density of sample's wo w.r.t. solid angle). */
typedef int (*mcv_bsdf_pair_fn)(const double *in, size_t n, double *out, void *user);

/** A BSDF as callbacks. Initialise it with MCV_BSDF_INIT (callbacks NULL, reflection only,
 *  reciprocal, not lossless, ior 1 on both sides, default checks and sweep) and set the rest. */
typedef struct mcv_bsdf {
    /** sizeof(mcv_bsdf) (MCV_BSDF_INIT sets it): mcv_test_bsdf refuses any other value. */
    size_t struct_size;
    /** The model's name (UTF-8, not NULL): keys the random streams with the seed. */
    const char *name;
    /** Passed unchanged to every callback. */
    void *user;
    mcv_bsdf_sample_fn sample;
    mcv_bsdf_pair_fn eval;
    mcv_bsdf_pair_fn pdf;
    /** MCV_LOBE_REFLECTION, MCV_LOBE_TRANSMISSION, or both or-ed. */
    int lobes;
    /** Non-zero: f(wi, wo) n(wi)^2 = f(wo, wi) n(wo)^2 is checked. */
    int reciprocal;
    /** Non-zero: the albedo must be 1 at every wi. */
    int lossless;
    /** Indices of refraction above (z > 0) and below the surface (> 0). */
    double ior_above;
    double ior_below;
    /** Samples per direction through the pointwise checks (0: 10^5). */
    uint64_t checks;
    /** Polar angles of wi in degrees, azimuth 1 rad (above 90: from below); NULL: 0, 45, 80
     *  and, with transmission, 180, 135, 100. */
    const double *incident_deg;
    size_t n_incident;
} mcv_bsdf;

/** An mcv_bsdf with the defaults above and struct_size = sizeof(mcv_bsdf). */
static inline mcv_bsdf mcv_bsdf_init(void) {
#ifdef __cplusplus
    mcv_bsdf b = {};
#else
    mcv_bsdf b = {0};
#endif
    b.struct_size = sizeof(mcv_bsdf);
    b.lobes = MCV_LOBE_REFLECTION;
    b.reciprocal = 1;
    b.ior_above = 1.0;
    b.ior_below = 1.0;
    return b;
}

/** Initialiser of an mcv_bsdf (`mcv_bsdf b = MCV_BSDF_INIT;`): see mcv_bsdf_init. */
#define MCV_BSDF_INIT mcv_bsdf_init()

/** Opaque BSDF test outcome. */
typedef struct mcv_bsdf_outcome mcv_bsdf_outcome;

/** Test `bsdf`. From `config`: samples (returned directions per incident direction in the
 *  chi-square test), seed, alpha (the sweep's family-wise false-alarm rate), resolution, batch
 *  (most rows per callback call) and threads (the library's own work). On MCV_OK *out holds
 *  the outcome (free it with mcv_bsdf_outcome_free); on an error (a NULL pointer, a wrong
 *  struct_size, a missing callback, bad lobes, ior or angles, samples or checks above 2 10^7)
 *  *out is NULL and mcv_last_error says why. */
int mcv_test_bsdf(const mcv_config *config, const mcv_bsdf *bsdf, mcv_bsdf_outcome **out);
/** Free a BSDF outcome and the strings it lent (NULL does nothing). */
void mcv_bsdf_outcome_free(mcv_bsdf_outcome *o);
/** *out = 1 if every incident direction passed every check, else 0. */
int mcv_bsdf_outcome_accepted(const mcv_bsdf_outcome *o, int *out);
/** The first failing direction's reason (it opens with the check's name), or a summary. */
int mcv_bsdf_outcome_reason(const mcv_bsdf_outcome *o, const char **out);
/** The whole outcome as JSON (every field of every direction). */
int mcv_bsdf_outcome_json(const mcv_bsdf_outcome *o, const char **out);
/** Number of incident directions tested. */
int mcv_bsdf_outcome_incidents(const mcv_bsdf_outcome *o, size_t *out);
/** Direction k's polar angle in degrees and whether it passed (1) or not (0). */
int mcv_bsdf_outcome_incident(const mcv_bsdf_outcome *o, size_t k, double *theta_deg,
                              int *passed);
/** Direction k's failed check ("sample", "values", "sample pdf", "weight", "reachability",
 *  "support", "reciprocity", "normalisation", "distribution", "furnace", "callback", ...; ""
 *  when it passed) and its reason; valid until the outcome is freed. */
int mcv_bsdf_outcome_incident_reason(const mcv_bsdf_outcome *o, size_t k, const char **check,
                                     const char **reason);
/** Direction k's numbers, NaN when their step did not run: the chi-square p-value, the pdf's
 *  integral over the sphere, the fraction of draws sample returned, the furnace albedo (exact
 *  cell integrals of eval |cos|) and the mean weight. */
int mcv_bsdf_outcome_incident_values(const mcv_bsdf_outcome *o, size_t k, double *p_value,
                                     double *pdf_integral, double *returned_fraction,
                                     double *albedo, double *mean_weight);

#ifdef __cplusplus
} /* extern "C" */
#endif

#endif /* MCVERIFY_H */
