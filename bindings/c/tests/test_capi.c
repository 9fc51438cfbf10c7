/* The C API's test program (bindings/c/ci.sh compiles it with the machine's cc against
 * libmcverify.a and runs it): a correct warp accepted, wrong densities rejected with their
 * reasons, bad arguments reported with their messages, a failing callback named in the reason,
 * the float variants (also a float stream sampler), a stream sampler, a line warp, threads = 1
 * (no concurrent calls), a lat-long support (a density with azimuthal jumps inside cells
 * accepted, bad pieces refused with the core's messages), the check-count and tolerance
 * setters, and the ABI guard (a warp struct of another size refused, naming both sizes).
 * Exit status 0 when every check passes; each failure prints its line and the check. */

#include "mcverify.h"

#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const double PI = 3.14159265358979323846;
static int failures = 0;

#define CHECK(cond)                                                                   \
    do {                                                                              \
        if (!(cond)) {                                                                \
            fprintf(stderr, "%s:%d: check failed: %s\n", __FILE__, __LINE__, #cond);  \
            failures++;                                                               \
        }                                                                             \
    } while (0)

/* Status must be MCV_OK; otherwise print the library's message. */
#define OK(call)                                                                      \
    do {                                                                              \
        int status_ = (call);                                                         \
        if (status_ != MCV_OK) {                                                      \
            fprintf(stderr, "%s:%d: %s returned %d: %s\n", __FILE__, __LINE__, #call, \
                    status_, mcv_last_error());                                       \
            failures++;                                                               \
        }                                                                             \
    } while (0)

/* ---- A cosine-weighted hemisphere by inversion, in double and in float ---------------------- */

static int cosine_sample(const double *u, size_t n, double *out, void *user) {
    (void)user;
    for (size_t i = 0; i < n; i++) {
        double r = sqrt(u[2 * i]), phi = 2.0 * PI * u[2 * i + 1];
        out[3 * i] = r * cos(phi);
        out[3 * i + 1] = r * sin(phi);
        out[3 * i + 2] = sqrt(1.0 - u[2 * i]);
    }
    return 0;
}

static int cosine_pdf(const double *p, size_t n, double *out, void *user) {
    (void)user;
    for (size_t i = 0; i < n; i++) {
        double z = p[3 * i + 2];
        out[i] = z >= 0.0 ? z / PI : 0.0;
    }
    return 0;
}

static int cosine_inverse(const double *p, size_t n, double *out, void *user) {
    (void)user;
    for (size_t i = 0; i < n; i++) {
        double x = p[3 * i], y = p[3 * i + 1];
        double u2 = atan2(y, x) / (2.0 * PI);
        out[2 * i] = x * x + y * y;
        out[2 * i + 1] = u2 < 0.0 ? u2 + 1.0 : u2;
    }
    return 0;
}

/* Wrong: the uniform hemisphere's density for cosine-distributed samples (integrates to 1). */
static int uniform_pdf(const double *p, size_t n, double *out, void *user) {
    (void)user;
    for (size_t i = 0; i < n; i++) out[i] = p[3 * i + 2] >= 0.0 ? 1.0 / (2.0 * PI) : 0.0;
    return 0;
}

/* Wrong: twice the right density (integrates to 2). */
static int double_pdf(const double *p, size_t n, double *out, void *user) {
    cosine_pdf(p, n, out, user);
    for (size_t i = 0; i < n; i++) out[i] *= 2.0;
    return 0;
}

/* Fails: a density that reports an error code. */
static int failing_pdf(const double *p, size_t n, double *out, void *user) {
    (void)p, (void)n, (void)out, (void)user;
    return 42;
}

static int cosine_sample_f(const float *u, size_t n, float *out, void *user) {
    (void)user;
    for (size_t i = 0; i < n; i++) {
        float r = sqrtf(u[2 * i]), phi = 2.0f * (float)PI * u[2 * i + 1];
        out[3 * i] = r * cosf(phi);
        out[3 * i + 1] = r * sinf(phi);
        out[3 * i + 2] = sqrtf(1.0f - u[2 * i]);
    }
    return 0;
}

static int cosine_pdf_f(const float *p, size_t n, float *out, void *user) {
    (void)user;
    for (size_t i = 0; i < n; i++) out[i] = p[3 * i + 2] >= 0.0f ? p[3 * i + 2] / (float)PI : 0.0f;
    return 0;
}

static int cosine_inverse_f(const float *p, size_t n, float *out, void *user) {
    (void)user;
    for (size_t i = 0; i < n; i++) {
        float x = p[3 * i], y = p[3 * i + 1];
        float u2 = atan2f(y, x) / (2.0f * (float)PI);
        out[2 * i] = x * x + y * y;
        out[2 * i + 1] = u2 < 0.0f ? u2 + 1.0f : u2;
    }
    return 0;
}

/* ---- Concurrency probe: counts calls in flight and the threads that made them --------------- */

typedef struct {
    pthread_mutex_t lock;
    int in_flight, max_in_flight, calls;
    pthread_t first;
    int other_threads;
} probe;

static void probe_enter(probe *pr) {
    pthread_mutex_lock(&pr->lock);
    if (pr->calls++ == 0) pr->first = pthread_self();
    else if (!pthread_equal(pr->first, pthread_self())) pr->other_threads++;
    if (++pr->in_flight > pr->max_in_flight) pr->max_in_flight = pr->in_flight;
    pthread_mutex_unlock(&pr->lock);
}

static void probe_leave(probe *pr) {
    pthread_mutex_lock(&pr->lock);
    pr->in_flight--;
    pthread_mutex_unlock(&pr->lock);
}

static int probed_sample(const double *u, size_t n, double *out, void *user) {
    probe_enter(user);
    int r = cosine_sample(u, n, out, NULL);
    probe_leave(user);
    return r;
}

static int probed_pdf(const double *p, size_t n, double *out, void *user) {
    probe_enter(user);
    int r = cosine_pdf(p, n, out, NULL);
    probe_leave(user);
    return r;
}

/* ---- A stream sampler: the unit disk by rejection --------------------------------------- */

static int disk_rejection(mcv_rng *rng, size_t n, double *out, void *user) {
    (void)user;
    for (size_t i = 0; i < n; i++) {
        double x, y;
        do {
            x = 2.0 * mcv_rng_uniform(rng) - 1.0;
            y = 2.0 * mcv_rng_uniform(rng) - 1.0;
        } while (x * x + y * y >= 1.0);
        out[2 * i] = x;
        out[2 * i + 1] = y;
    }
    return 0;
}

static int disk_pdf(const double *p, size_t n, double *out, void *user) {
    (void)user;
    for (size_t i = 0; i < n; i++) {
        double x = p[2 * i], y = p[2 * i + 1];
        out[i] = x * x + y * y <= 1.0 ? 1.0 / PI : 0.0;
    }
    return 0;
}

/* The same disk drawn in float from float uniforms. */
static int disk_rejection_f(mcv_rng *rng, size_t n, float *out, void *user) {
    (void)user;
    for (size_t i = 0; i < n; i++) {
        float x, y;
        do {
            x = 2.0f * mcv_rng_uniform_f(rng) - 1.0f;
            y = 2.0f * mcv_rng_uniform_f(rng) - 1.0f;
        } while (x * x + y * y >= 1.0f);
        out[2 * i] = x;
        out[2 * i + 1] = y;
    }
    return 0;
}

/* ---- A line warp: x = sqrt(u) on [0, 1], density 2x ------------------------------------- */

static int sqrt_sample(const double *u, size_t n, double *out, void *user) {
    (void)user;
    for (size_t i = 0; i < n; i++) out[i] = sqrt(u[2 * i]);
    return 0;
}

static int ramp_pdf(const double *p, size_t n, double *out, void *user) {
    (void)user;
    for (size_t i = 0; i < n; i++) out[i] = p[i] >= 0.0 && p[i] <= 1.0 ? 2.0 * p[i] : 0.0;
    return 0;
}

static int sqrt_inverse(const double *p, size_t n, double *out, void *user) {
    (void)user;
    for (size_t i = 0; i < n; i++) out[i] = p[i] * p[i];
    return 0;
}

/* Three azimuth sectors of weights 1 : 2 : 3, uniform in z over the sphere: a density that jumps
 * at phi = 2 pi / 3 and 4 pi / 3, inside cells of the default 101-cell grid. u.x picks the
 * sector (by its CDF 1/6, 1/2, 1) and, rescaled, the azimuth inside it; u.y the height. */
static int sectors_sample(const double *u, size_t n, double *out, void *user) {
    (void)user;
    for (size_t i = 0; i < n; i++) {
        double a = 6.0 * u[2 * i], t;
        int k;
        if (a < 1.0) { k = 0; t = a; } else if (a < 3.0) { k = 1; t = (a - 1.0) / 2.0; }
        else { k = 2; t = (a - 3.0) / 3.0; }
        double phi = 2.0 * PI * (k + t) / 3.0, z = 2.0 * u[2 * i + 1] - 1.0;
        double r = sqrt(fmax(0.0, 1.0 - z * z));
        out[3 * i] = r * cos(phi);
        out[3 * i + 1] = r * sin(phi);
        out[3 * i + 2] = z;
    }
    return 0;
}

/* pdf = w_k / (solid angle of a sector) = (k + 1) / 6 / (4 pi / 3). */
static int sectors_pdf(const double *w, size_t n, double *out, void *user) {
    (void)user;
    for (size_t i = 0; i < n; i++) {
        double phi = atan2(w[3 * i + 1], w[3 * i]);
        if (phi < 0.0) phi += 2.0 * PI;
        int k = (int)(phi / (2.0 * PI) * 3.0);
        if (k > 2) k = 2;
        out[i] = (k + 1) / 6.0 / (4.0 * PI / 3.0);
    }
    return 0;
}

/* ---- Helpers ------------------------------------------------------------------------------- */

static mcv_warp cosine_warp(void) {
    mcv_warp w = MCV_WARP_INIT;
    w.name = "c_cosine_hemisphere";
    w.sample = cosine_sample;
    w.pdf = cosine_pdf;
    w.inverse = cosine_inverse;
    return w;
}

static mcv_support *hemisphere(void) {
    mcv_support *s = NULL;
    OK(mcv_support_new(MCV_SPHERE, &s));
    OK(mcv_support_add_hemisphere(s));
    return s;
}

static mcv_config *config(uint64_t samples) {
    mcv_config *c = NULL;
    OK(mcv_config_new(&c));
    OK(mcv_config_set_samples(c, samples));
    return c;
}

/* Run a test that must return MCV_OK; print its verdict line. */
static mcv_outcome *run(const mcv_config *c, const mcv_support *s, const mcv_warp *w) {
    mcv_outcome *o = NULL;
    OK(mcv_test_warp(c, s, w, &o));
    CHECK(o != NULL);
    if (o) {
        int acc = 0;
        double p = NAN;
        const char *why = NULL;
        OK(mcv_outcome_accepted(o, &acc));
        OK(mcv_outcome_p_value(o, &p));
        OK(mcv_outcome_reason(o, &why));
        printf("  %-28s %s  p = %.4g  (%s)\n", w->name, acc ? "accepted" : "REJECTED", p, why);
    }
    return o;
}

static int accepted(const mcv_outcome *o) {
    int acc = -1;
    OK(mcv_outcome_accepted(o, &acc));
    return acc;
}

static const char *reason(const mcv_outcome *o) {
    const char *why = "";
    OK(mcv_outcome_reason(o, &why));
    return why;
}

/* The call must fail with `code` and a message containing `needle`; print the message. */
static void expect_error(int status, int code, const char *needle, const char *what) {
    const char *msg = mcv_last_error();
    printf("  %-28s -> %d: %s\n", what, status, msg);
    CHECK(status == code);
    CHECK(strstr(msg, needle) != NULL);
}

/* ---- The tests ----------------------------------------------------------------------------- */

static void test_correct_warp(void) {
    puts("correct warp:");
    mcv_config *c = config(1000000);
    mcv_support *s = hemisphere();
    mcv_warp w = cosine_warp();
    mcv_outcome *o = run(c, s, &w);
    CHECK(accepted(o) == 1);
    double integral, inv_err, stat, p;
    int64_t dof;
    uint64_t n;
    OK(mcv_outcome_pdf_integral(o, &integral));
    OK(mcv_outcome_max_inverse_error(o, &inv_err));
    OK(mcv_outcome_statistic(o, &stat));
    OK(mcv_outcome_p_value(o, &p));
    OK(mcv_outcome_dof(o, &dof));
    OK(mcv_outcome_samples(o, &n));
    CHECK(fabs(integral - 1.0) < 1e-6);
    CHECK(inv_err < 1e-9);
    CHECK(stat > 0.0 && dof > 100 && p >= 0.01 && n == 1000000);
    uint32_t nx, ny;
    const uint64_t *obs;
    const double *exp_;
    OK(mcv_outcome_histogram(o, &nx, &ny, &obs, &exp_));
    /* The resolution rule's cells: 50 rows of equal probability over the hemisphere (the
       support's box) and one empty row below it, where any sample is a stray. */
    CHECK(nx == 101 && ny == 51);
    uint64_t total = 0;
    double expected = 0.0;
    for (uint32_t i = 0; i < nx * ny; i++) total += obs[i], expected += exp_[i];
    CHECK(total == 1000000);
    CHECK(fabs(expected - 1e6) < 1.0);
    const char *name, *json;
    OK(mcv_outcome_name(o, &name));
    OK(mcv_outcome_json(o, &json));
    CHECK(strcmp(name, "c_cosine_hemisphere") == 0);
    CHECK(strstr(json, "\"accepted\":true") != NULL);

    /* Same seed, N and name: the same statistic on one thread as on all of them. */
    OK(mcv_config_set_threads(c, 1));
    mcv_outcome *o1 = run(c, s, &w);
    double stat1;
    OK(mcv_outcome_statistic(o1, &stat1));
    CHECK(stat1 == stat);
    mcv_outcome_free(o1);
    mcv_outcome_free(o);
    mcv_support_free(s);
    mcv_config_free(c);
}

static void test_wrong_pdfs(void) {
    puts("wrong densities:");
    mcv_config *c = config(1000000);
    mcv_support *s = hemisphere();
    mcv_warp w = cosine_warp();
    w.name = "cosine samples, uniform pdf";
    w.pdf = uniform_pdf;
    w.inverse = NULL;
    mcv_outcome *o = run(c, s, &w);
    CHECK(accepted(o) == 0);
    CHECK(strstr(reason(o), "p = ") != NULL && strstr(reason(o), "< alpha") != NULL);
    mcv_outcome_free(o);

    w.name = "cosine samples, 2x pdf";
    w.pdf = double_pdf;
    o = run(c, s, &w);
    CHECK(accepted(o) == 0);
    CHECK(strstr(reason(o), "integrates to 2") != NULL);
    mcv_outcome_free(o);
    mcv_support_free(s);
    mcv_config_free(c);
}

static void test_failing_callback(void) {
    puts("failing callback:");
    mcv_config *c = config(100000);
    mcv_support *s = hemisphere();
    mcv_warp w = cosine_warp();
    w.pdf = failing_pdf;
    mcv_outcome *o = run(c, s, &w);
    CHECK(accepted(o) == 0);
    CHECK(strstr(reason(o), "the pdf callback of warp \"c_cosine_hemisphere\"") != NULL);
    CHECK(strstr(reason(o), "error code 42") != NULL);
    double p;
    OK(mcv_outcome_p_value(o, &p));
    CHECK(isnan(p));
    uint32_t nx = 7, ny = 7;
    const uint64_t *obs = (const uint64_t *)&nx;
    const double *exp_ = (const double *)&nx;
    OK(mcv_outcome_histogram(o, &nx, &ny, &obs, &exp_));
    CHECK(nx == 0 && ny == 0 && obs == NULL && exp_ == NULL);
    mcv_outcome_free(o);
    mcv_support_free(s);
    mcv_config_free(c);
}

static void test_bad_arguments(void) {
    puts("bad arguments:");
    mcv_config *c = config(1000);
    mcv_support *s = hemisphere();
    mcv_warp w = cosine_warp();
    mcv_outcome *o = (mcv_outcome *)&w;

    expect_error(mcv_config_set_samples(c, (uint64_t)1 << 41), MCV_ERR_INVALID,
                 "samples = 2199023255552 is above the limit of 2^40", "samples 2^41");
    uint64_t n = 0;
    (void)n;
    expect_error(mcv_config_set_resolution(c, 0, 5), MCV_ERR_INVALID,
                 "histogram resolution 0 x 5 is invalid: each side must be in 1..=4096",
                 "resolution 0 x 5");
    expect_error(mcv_config_set_alpha(c, 1.5), MCV_ERR_INVALID, "alpha = 1.5 must lie in [0, 1]",
                 "alpha 1.5");
    expect_error(mcv_config_set_precision(c, 16), MCV_ERR_INVALID, "precision = 16 is unknown",
                 "precision 16");
    expect_error(mcv_config_set_batch(c, 0), MCV_ERR_INVALID, "batch = 0", "batch 0");
    expect_error(mcv_config_set_threads(c, 100000), MCV_ERR_INVALID, "limit of 1024",
                 "threads 100000");
    mcv_support *bad = NULL;
    expect_error(mcv_support_new(7, &bad), MCV_ERR_INVALID, "domain = 7 is unknown",
                 "domain 7");
    CHECK(bad == NULL);
    expect_error(mcv_support_add_disk(s, 0.0, 0.0, 1.0), MCV_ERR_INVALID,
                 "the support plane does not fit a sphere domain", "disk on a sphere");
    expect_error(mcv_support_set_bounds(s, 0, 0, 1, 1), MCV_ERR_INVALID, "no bounds",
                 "bounds on a sphere");
    expect_error(mcv_support_add_band(s, 0.5, 0.2), MCV_ERR_INVALID, "lower end", "band [0.5, 0.2]");
    expect_error(mcv_support_add_polygon(NULL, NULL, 0), MCV_ERR_NULL, "support is NULL",
                 "NULL support");
    expect_error(mcv_test_warp(NULL, s, &w, &o), MCV_ERR_NULL, "mcv_test_warp: config is NULL",
                 "NULL config");
    CHECK(o == NULL);
    mcv_warp two = w;
    two.sample_f = cosine_sample_f;
    expect_error(mcv_test_warp(c, s, &two, &o), MCV_ERR_INVALID, "exactly one of sample",
                 "two samplers");
    mcv_warp none = w;
    none.pdf = NULL;
    expect_error(mcv_test_warp(c, s, &none, &o), MCV_ERR_INVALID, "exactly one of pdf",
                 "no pdf");
    mcv_warp unnamed = w;
    unnamed.name = NULL;
    expect_error(mcv_test_warp(c, s, &unnamed, &o), MCV_ERR_NULL, "warp->name is NULL",
                 "no name");
    /* A plane support whose bounds are empty. */
    mcv_support *plane = NULL;
    OK(mcv_support_new(MCV_PLANE, &plane));
    expect_error(mcv_support_set_bounds(plane, 1, 0, 0, 1), MCV_ERR_INVALID, "is empty or not finite",
                 "empty bounds");
    /* A failed setter left the config as it was: the test still runs. */
    o = run(c, s, &w);
    uint64_t samples = 0;
    OK(mcv_outcome_samples(o, &samples));
    CHECK(samples == 1000);
    /* After a success the message is empty. */
    CHECK(strcmp(mcv_last_error(), "") == 0);
    mcv_outcome_free(o);
    mcv_support_free(plane);
    mcv_support_free(s);
    mcv_config_free(c);
    /* Freeing NULL is allowed. */
    mcv_config_free(NULL);
    mcv_support_free(NULL);
    mcv_outcome_free(NULL);
}

static void test_lat_long_support(void) {
    puts("lat-long support:");
    mcv_config *c = config(1000000);
    mcv_warp w = MCV_WARP_INIT;
    w.name = "c_three_sectors";
    w.sample = sectors_sample;
    w.pdf = sectors_pdf;
    /* Declared as one row x three sectors, the jumps are cut exactly: accepted at the default grid
     * (alpha 1 %, seed 0 fixed up front). */
    mcv_support *s = NULL;
    OK(mcv_support_new(MCV_SPHERE, &s));
    const double edges[] = {-1.0, 1.0};
    OK(mcv_support_add_lat_long(s, edges, 2, 3));
    mcv_outcome *o = run(c, s, &w);
    CHECK(accepted(o) == 1);
    double integral = 0.0;
    OK(mcv_outcome_pdf_integral(o, &integral));
    CHECK(fabs(integral - 1.0) < 1e-9);
    mcv_outcome_free(o);
    /* Bad pieces: the core's messages, after the function's name. */
    const double one[] = {0.0}, nan_edge[] = {0.0, NAN}, flat[] = {0.0, 0.5, 0.5};
    expect_error(mcv_support_add_lat_long(s, NULL, 2, 3), MCV_ERR_NULL,
                 "mcv_support_add_lat_long: z_edges is NULL", "NULL z_edges");
    expect_error(mcv_support_add_lat_long(s, one, 1, 3), MCV_ERR_INVALID,
                 "mcv_support_add_lat_long: z_edges has 1 values: need 2..=65537", "one edge");
    expect_error(mcv_support_add_lat_long(s, nan_edge, 2, 3), MCV_ERR_INVALID,
                 "z_edges[1] = NaN must be finite and inside [-1, 1]", "NaN edge");
    expect_error(mcv_support_add_lat_long(s, flat, 3, 3), MCV_ERR_INVALID,
                 "z_edges[2] = 0.5 must be above z_edges[1] = 0.5", "repeated edge");
    expect_error(mcv_support_add_lat_long(s, edges, 2, 0), MCV_ERR_INVALID,
                 "phi_cells = 0 must be in 1..=2^16", "no sectors");
    mcv_support *plane = NULL;
    OK(mcv_support_new(MCV_PLANE, &plane));
    expect_error(mcv_support_add_lat_long(plane, edges, 2, 3), MCV_ERR_INVALID,
                 "the support sphere does not fit a plane domain", "lat-long on a plane");
    mcv_support_free(plane);
    mcv_support_free(s);
    mcv_config_free(c);
}

static void test_float_variants(void) {
    puts("float variants (precision f32):");
    mcv_config *c = config(1000000);
    OK(mcv_config_set_precision(c, MCV_F32));
    mcv_support *s = hemisphere();
    mcv_warp w = MCV_WARP_INIT;
    w.name = "c_cosine_hemisphere_f32";
    w.sample_f = cosine_sample_f;
    w.pdf_f = cosine_pdf_f;
    w.inverse_f = cosine_inverse_f;
    mcv_outcome *o = run(c, s, &w);
    CHECK(accepted(o) == 1);
    double inv_err;
    OK(mcv_outcome_max_inverse_error(o, &inv_err));
    printf("  f32 inverse round trip: %.3g\n", inv_err);
    CHECK(inv_err > 0.0 && inv_err < 1e-3);
    mcv_outcome_free(o);
    /* Wrong float code is still rejected. */
    w.name = "c_cosine_f32_uniform_pdf";
    w.pdf_f = NULL;
    w.pdf = uniform_pdf;
    w.inverse_f = NULL;
    o = run(c, s, &w);
    CHECK(accepted(o) == 0);
    mcv_outcome_free(o);
    mcv_support_free(s);
    mcv_config_free(c);
}

static void test_one_thread(void) {
    puts("threads = 1:");
    probe pr;
    memset(&pr, 0, sizeof pr);
    pthread_mutex_init(&pr.lock, NULL);
    mcv_config *c = config(1000000);
    OK(mcv_config_set_threads(c, 1));
    OK(mcv_config_set_batch(c, 10000));
    mcv_support *s = hemisphere();
    mcv_warp w = MCV_WARP_INIT;
    w.name = "c_cosine_probed";
    w.user = &pr;
    w.sample = probed_sample;
    w.pdf = probed_pdf;
    mcv_outcome *o = run(c, s, &w);
    CHECK(accepted(o) == 1);
    printf("  %d calls, at most %d at once, %d from another thread\n", pr.calls, pr.max_in_flight,
           pr.other_threads);
    CHECK(pr.calls >= 100);
    CHECK(pr.max_in_flight == 1);
    CHECK(pr.other_threads == 0);
    CHECK(!pthread_equal(pr.first, pthread_self()));
    mcv_outcome_free(o);
    mcv_support_free(s);
    mcv_config_free(c);
    pthread_mutex_destroy(&pr.lock);
}

static void test_stream_and_line(void) {
    puts("stream sampler and line warp:");
    mcv_config *c = config(1000000);
    mcv_support *disk = NULL;
    OK(mcv_support_new(MCV_PLANE, &disk));
    OK(mcv_support_add_disk(disk, 0.0, 0.0, 1.0));
    mcv_warp w = MCV_WARP_INIT;
    w.name = "c_disk_rejection";
    w.sample_stream = disk_rejection;
    w.pdf = disk_pdf;
    mcv_outcome *o = run(c, disk, &w);
    CHECK(accepted(o) == 1);
    mcv_outcome_free(o);

    /* The float stream form, at single precision. */
    OK(mcv_config_set_precision(c, MCV_F32));
    w.name = "c_disk_rejection_f";
    w.sample_stream = NULL;
    w.sample_stream_f = disk_rejection_f;
    o = run(c, disk, &w);
    CHECK(accepted(o) == 1);
    mcv_outcome_free(o);
    OK(mcv_config_set_precision(c, MCV_F64));

    mcv_support *line = NULL;
    OK(mcv_support_new(MCV_LINE, &line));
    OK(mcv_support_add_interval(line, 0.0, 1.0));
    w = mcv_warp_init();
    w.name = "c_sqrt_line";
    w.sample = sqrt_sample;
    w.pdf = ramp_pdf;
    w.inverse = sqrt_inverse;
    o = run(c, line, &w);
    CHECK(accepted(o) == 1);
    mcv_outcome_free(o);
    mcv_support_free(line);
    mcv_support_free(disk);
    mcv_config_free(c);
}

static void test_checks_and_tolerances(void) {
    puts("check counts and tolerances:");
    mcv_config *c = config(1000000);
    expect_error(mcv_config_set_integral_tolerance(c, -1.0), MCV_ERR_INVALID,
                 "mcv_config_set_integral_tolerance: chi-square config: integral_tolerance = -1 "
                 "must be a number >= 0",
                 "integral_tolerance -1");
    expect_error(mcv_config_set_inverse_tolerance(c, NAN), MCV_ERR_INVALID,
                 "inverse_tolerance = NaN must be a number >= 0", "inverse_tolerance NaN");
    expect_error(mcv_config_set_min_expected(c, -5.0), MCV_ERR_INVALID,
                 "min_expected = -5 must be a number >= 0", "min_expected -5");
    expect_error(mcv_config_set_pdf_checks(c, (uint64_t)1 << 25), MCV_ERR_INVALID,
                 "pdf_checks = 33554432 is above the limit of 2^24 = 16777216", "pdf_checks 2^25");
    expect_error(mcv_config_set_inverse_checks(c, (uint64_t)1 << 25), MCV_ERR_INVALID,
                 "inverse_checks = 33554432 is above the limit of 2^24", "inverse_checks 2^25");
    expect_error(mcv_config_set_jacobian_checks(c, (uint64_t)1 << 25), MCV_ERR_INVALID,
                 "jacobian_checks = 33554432 is above the limit of 2^24", "jacobian_checks 2^25");
    mcv_support *s = hemisphere();
    mcv_warp w = cosine_warp();

    /* The uniform hemisphere's density for cosine samples, with the inverse: the pointwise
     * Jacobian check rejects it first; with jacobian_checks = 0 the histogram does. */
    w.name = "cosine samples, uniform pdf";
    w.pdf = uniform_pdf;
    mcv_outcome *o = run(c, s, &w);
    CHECK(accepted(o) == 0 && strstr(reason(o), "|det DT(u)|") != NULL);
    mcv_outcome_free(o);
    OK(mcv_config_set_jacobian_checks(c, 0));
    o = run(c, s, &w);
    CHECK(accepted(o) == 0 && strstr(reason(o), "< alpha") != NULL);
    mcv_outcome_free(o);

    /* Twice the density: rejected for its integral, unless the tolerance allows 2. */
    w.name = "cosine samples, 2x pdf";
    w.pdf = double_pdf;
    w.inverse = NULL;
    o = run(c, s, &w);
    CHECK(accepted(o) == 0 && strstr(reason(o), "integrates to 2") != NULL);
    mcv_outcome_free(o);
    OK(mcv_config_set_integral_tolerance(c, 1.5));
    o = run(c, s, &w);
    CHECK(accepted(o) == 0 && strstr(reason(o), "integrates to") == NULL);
    mcv_outcome_free(o);
    OK(mcv_config_set_integral_tolerance(c, 1e-3));

    /* The correct warp's inverse rounds (a round trip error ~1e-16): a tolerance of 0 rejects
     * it; inverse_checks = 0 skips the round trip. */
    w = cosine_warp();
    OK(mcv_config_set_inverse_tolerance(c, 0.0));
    o = run(c, s, &w);
    CHECK(accepted(o) == 0 && strstr(reason(o), "inverse") != NULL);
    mcv_outcome_free(o);
    OK(mcv_config_set_inverse_checks(c, 0));
    OK(mcv_config_set_pdf_checks(c, 16));
    o = run(c, s, &w);
    CHECK(accepted(o) == 1);
    mcv_outcome_free(o);
    OK(mcv_config_set_inverse_tolerance(c, 1e-6));

    /* Pooling every cell (min_expected above N) leaves no degrees of freedom. */
    w = cosine_warp();
    OK(mcv_config_set_min_expected(c, 1e7));
    o = run(c, s, &w);
    CHECK(accepted(o) == 0 && strstr(reason(o), "dof = 0") != NULL);
    mcv_outcome_free(o);
    mcv_support_free(s);
    mcv_config_free(c);
}

static void test_abi(void) {
    puts("ABI guard:");
    printf("  header ABI %d, library ABI %d, sizeof(mcv_warp) = %zu\n", MCV_ABI_VERSION,
           mcv_abi_version(), sizeof(mcv_warp));
    CHECK(mcv_abi_version() == MCV_ABI_VERSION);
    mcv_warp init = MCV_WARP_INIT;
    CHECK(init.struct_size == sizeof(mcv_warp));
    CHECK(init.name == NULL && init.sample == NULL && init.sample_stream_f == NULL);
    mcv_config *c = config(1000);
    mcv_support *s = hemisphere();
    mcv_warp w = cosine_warp();
    mcv_outcome *o = (mcv_outcome *)&w;
    char needle[160];
    /* A program built against an older header (a smaller struct) is refused, both sizes named. */
    w.struct_size = sizeof(mcv_warp) - sizeof(void *);
    snprintf(needle, sizeof needle,
             "warp->struct_size = %zu, but this library's mcv_warp is %zu bytes",
             w.struct_size, sizeof(mcv_warp));
    expect_error(mcv_test_warp(c, s, &w, &o), MCV_ERR_INVALID, needle, "smaller struct");
    CHECK(o == NULL);
    w.struct_size = 0;
    expect_error(mcv_test_warp(c, s, &w, &o), MCV_ERR_INVALID,
                 "warp->struct_size = 0 (0: never set)", "struct_size unset");
    w.struct_size = sizeof(mcv_warp);
    o = run(c, s, &w);
    CHECK(accepted(o) == 1);
    mcv_outcome_free(o);
    mcv_support_free(s);
    mcv_config_free(c);
}

int main(void) {
    setvbuf(stdout, NULL, _IONBF, 0);
    printf("mcverify %s\n", mcv_version());
    test_correct_warp();
    test_wrong_pdfs();
    test_failing_callback();
    test_bad_arguments();
    test_lat_long_support();
    test_float_variants();
    test_one_thread();
    test_stream_and_line();
    test_checks_and_tolerances();
    test_abi();
    if (failures) {
        fprintf(stderr, "%d check(s) failed\n", failures);
        return 1;
    }
    puts("all C API checks passed");
    return 0;
}
