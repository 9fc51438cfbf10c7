/* The BSDF adapter from C (mcv_test_bsdf): a Lambertian written in C is accepted, the same with
 * the weight missing its cosine is rejected by the `weight` check, and bad arguments are error
 * codes with messages. Sizes and seed fixed before the first run; the accepted case is a test at
 * family-wise false-alarm rate 1 %. */
#include "mcverify.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#define PI 3.14159265358979323846

static int failures = 0;
#define CHECK(cond, ...)                                   \
    do {                                                   \
        if (!(cond)) {                                     \
            fprintf(stderr, "FAIL %s:%d: ", __FILE__, __LINE__); \
            fprintf(stderr, __VA_ARGS__);                  \
            fprintf(stderr, "\n");                         \
            failures++;                                    \
        }                                                  \
    } while (0)

/* Cosine-weighted hemisphere by the polar map; `user` points to the albedo, and to a flag that
 * drops the cosine from the weight (the planted bug). */
typedef struct {
    double albedo;
    int no_cosine;
} lambert;

static int sample(const double *in, size_t n, double *out, int *valid, void *user) {
    const lambert *l = (const lambert *)user;
    for (size_t i = 0; i < n; i++) {
        const double *r = in + 6 * i;
        double *o = out + 5 * i;
        double rad = sqrt(r[4]), phi = 2.0 * PI * r[5];
        double z = sqrt(fmax(0.0, 1.0 - rad * rad));
        o[0] = rad * cos(phi);
        o[1] = rad * sin(phi);
        o[2] = z;
        o[3] = z / PI;
        o[4] = l->no_cosine ? (l->albedo / PI) / o[3] : l->albedo;
        valid[i] = r[2] > 0.0 && z > 0.0;
    }
    return 0;
}

static int eval(const double *in, size_t n, double *out, void *user) {
    const lambert *l = (const lambert *)user;
    for (size_t i = 0; i < n; i++) {
        const double *r = in + 6 * i;
        out[i] = (r[2] > 0.0 && r[5] > 0.0) ? l->albedo / PI : 0.0;
    }
    return 0;
}

static int pdf(const double *in, size_t n, double *out, void *user) {
    (void)user;
    for (size_t i = 0; i < n; i++) {
        const double *r = in + 6 * i;
        out[i] = (r[2] > 0.0 && r[5] > 0.0) ? r[5] / PI : 0.0;
    }
    return 0;
}

static int fails(const double *in, size_t n, double *out, void *user) {
    (void)in, (void)n, (void)out, (void)user;
    return 42;
}

int main(void) {
    mcv_config *cfg;
    if (mcv_config_new(&cfg) != MCV_OK) return 1;
    mcv_config_set_samples(cfg, 100000);
    mcv_config_set_seed(cfg, 1);

    lambert good = {0.8, 0};
    mcv_bsdf b = MCV_BSDF_INIT;
    b.name = "c lambertian";
    b.user = &good;
    b.sample = sample;
    b.eval = eval;
    b.pdf = pdf;
    b.checks = 20000;

    mcv_bsdf_outcome *out = NULL;
    int rc = mcv_test_bsdf(cfg, &b, &out);
    CHECK(rc == MCV_OK, "mcv_test_bsdf: %d %s", rc, mcv_last_error());
    int ok = 0;
    const char *why = "";
    size_t k = 0;
    mcv_bsdf_outcome_accepted(out, &ok);
    mcv_bsdf_outcome_reason(out, &why);
    mcv_bsdf_outcome_incidents(out, &k);
    CHECK(ok == 1, "the Lambertian was rejected: %s", why);
    CHECK(k == 3, "%zu incident directions, expected 3", k);
    for (size_t i = 0; i < k; i++) {
        double theta, p, a, frac, albedo, mean;
        int passed;
        mcv_bsdf_outcome_incident(out, i, &theta, &passed);
        mcv_bsdf_outcome_incident_values(out, i, &p, &a, &frac, &albedo, &mean);
        printf("theta_i = %4.1f: passed %d, p = %.3f, pdf integral %.6f, albedo %.6f (mean weight %.6f)\n",
               theta, passed, p, a, albedo, mean);
        CHECK(fabs(albedo - 0.8) < 1e-6, "albedo %.9f", albedo);
    }
    mcv_bsdf_outcome_free(out);

    /* The planted bug: weight = f / pdf without |cos theta_o|. */
    lambert bad = {0.8, 1};
    b.user = &bad;
    b.name = "c lambertian, weight without cosine";
    rc = mcv_test_bsdf(cfg, &b, &out);
    CHECK(rc == MCV_OK, "mcv_test_bsdf: %d %s", rc, mcv_last_error());
    mcv_bsdf_outcome_accepted(out, &ok);
    const char *check = "", *reason = "";
    mcv_bsdf_outcome_incident_reason(out, 0, &check, &reason);
    printf("planted: %s\n", reason);
    CHECK(ok == 0 && strcmp(check, "weight") == 0 && strncmp(reason, "weight:", 7) == 0,
          "expected a weight failure, got %s: %s", check, reason);
    mcv_bsdf_outcome_free(out);

    /* A callback's error code is the reason. */
    b.user = &good;
    b.pdf = fails;
    rc = mcv_test_bsdf(cfg, &b, &out);
    mcv_bsdf_outcome_incident_reason(out, 0, &check, &reason);
    CHECK(rc == MCV_OK && strcmp(check, "callback") == 0 &&
              strstr(reason, "the pdf callback of BSDF") && strstr(reason, "error code 42"),
          "got %s: %s", check, reason);
    mcv_bsdf_outcome_free(out);
    b.pdf = pdf;

    /* Bad arguments: error codes with messages, *out NULL, no callback run. */
    mcv_bsdf unset = b;
    unset.struct_size = 0;
    rc = mcv_test_bsdf(cfg, &unset, &out);
    CHECK(rc == MCV_ERR_INVALID && out == NULL && strstr(mcv_last_error(), "struct_size = 0"),
          "struct_size 0: %d %s", rc, mcv_last_error());
    mcv_bsdf no_eval = b;
    no_eval.eval = NULL;
    rc = mcv_test_bsdf(cfg, &no_eval, &out);
    CHECK(rc == MCV_ERR_INVALID && strstr(mcv_last_error(), "sample, eval and pdf must all be set"),
          "no eval: %d %s", rc, mcv_last_error());
    double angles[1] = {200.0};
    mcv_bsdf bad_angle = b;
    bad_angle.incident_deg = angles;
    bad_angle.n_incident = 1;
    rc = mcv_test_bsdf(cfg, &bad_angle, &out);
    CHECK(rc == MCV_ERR_INVALID && strstr(mcv_last_error(), "200"), "angle: %d %s", rc,
          mcv_last_error());
    rc = mcv_test_bsdf(NULL, &b, &out);
    CHECK(rc == MCV_ERR_NULL && strstr(mcv_last_error(), "config is NULL"), "NULL config: %d %s",
          rc, mcv_last_error());
    printf("last error for a NULL config: %s\n", mcv_last_error());

    mcv_config_free(cfg);
    if (failures) {
        fprintf(stderr, "%d failures\n", failures);
        return 1;
    }
    printf("C BSDF test: all checks passed\n");
    return 0;
}
