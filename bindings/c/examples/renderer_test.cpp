// How a renderer tests its own warps with mcverify from its unit tests (C++17). The warp here is
// written the way pbrt-v4 writes its sampling functions -- float math, Point2f in, Vector3f out,
// a separate PDF and inverse -- and is tested through the C API with the float callbacks and
// precision MCV_F32. bindings/c/ci.sh compiles and runs this file, so it cannot rot.
//
// In a GoogleTest suite the checks at the bottom read:
//
//     TEST(Sampling, CosineHemisphere) {
//         mcv::Result r = mcv::test_sphere_warp<CosineHemisphereWarp>("cosine_hemisphere");
//         EXPECT_TRUE(r.accepted) << r.reason;
//     }

#include "mcverify.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <mutex>
#include <stdexcept>
#include <string>

// ---- The renderer's code under test (pbrt-style) ------------------------------------------------

namespace render {

using Float = float;
constexpr Float Pi = 3.14159265358979323846f;
constexpr Float InvPi = 0.31830988618379067154f;

struct Point2f { Float x, y; };
struct Vector3f { Float x, y, z; };

inline Float SafeSqrt(Float x) { return std::sqrt(std::fmax(Float(0), x)); }

// Shirley-Chiu concentric map of [0,1)^2 onto the unit disk.
inline Point2f SampleUniformDiskConcentric(Point2f u) {
    Float a = 2 * u.x - 1, b = 2 * u.y - 1;
    if (a == 0 && b == 0) return {0, 0};
    Float r, theta;
    if (std::abs(a) > std::abs(b)) {
        r = a;
        theta = (Pi / 4) * (b / a);
    } else {
        r = b;
        theta = Pi / 2 - (Pi / 4) * (a / b);
    }
    return {r * std::cos(theta), r * std::sin(theta)};
}

// Its inverse: the disk back onto the square.
inline Point2f InvertUniformDiskConcentricSample(Point2f p) {
    Float r = std::sqrt(p.x * p.x + p.y * p.y);
    Float phi = std::atan2(p.y, p.x);
    if (phi < -Pi / 4) phi += 2 * Pi;  // phi in [-pi/4, 7pi/4)
    Float a, b;
    if (phi < Pi / 4) {                 // right wedge: r = a
        a = r;
        b = phi * a / (Pi / 4);
    } else if (phi < 3 * Pi / 4) {      // top wedge: r = b
        b = r;
        a = -(phi - Pi / 2) * b / (Pi / 4);
    } else if (phi < 5 * Pi / 4) {      // left wedge: r = -a
        a = -r;
        b = (phi - Pi) * a / (Pi / 4);
    } else {                            // bottom wedge: r = -b
        b = -r;
        a = -(phi - 3 * Pi / 2) * b / (Pi / 4);
    }
    return {(a + 1) / 2, (b + 1) / 2};
}

inline Vector3f SampleCosineHemisphere(Point2f u) {
    Point2f d = SampleUniformDiskConcentric(u);
    return {d.x, d.y, SafeSqrt(1 - d.x * d.x - d.y * d.y)};
}

inline Float CosineHemispherePDF(Float cosTheta) { return cosTheta * InvPi; }

inline Point2f InvertCosineHemisphereSample(Vector3f w) {
    return InvertUniformDiskConcentricSample({w.x, w.y});
}

}  // namespace render

// ---- A small C++ layer over the C API (what a renderer would keep in its test utilities) -------

namespace mcv {

struct Result {
    bool accepted = false;
    double p_value = NAN;
    std::string reason;
};

// Where a callback's exception message goes: exceptions must not cross the library's frames, so
// each callback catches them, keeps the first message, and returns an error code instead.
// Callbacks run on several threads at once, hence the lock.
struct Context {
    std::mutex lock;
    std::string error;
    void keep(const char *what) {
        std::lock_guard<std::mutex> g(lock);
        if (error.empty()) error = what;
    }
};

// Run `body` and map any exception to an error code (1: std::exception, 2: anything else).
template <class Body>
int guarded(void *user, Body &&body) noexcept {
    try {
        body();
        return 0;
    } catch (const std::exception &e) {
        static_cast<Context *>(user)->keep(e.what());
        return 1;
    } catch (...) {
        static_cast<Context *>(user)->keep("unknown exception");
        return 2;
    }
}

// Batch callbacks built from a warp type W with static Sample, Pdf, Inverse on floats. They may
// run on several threads at once (W's functions are pure, so that is fine).
template <class W>
struct SphereCallbacks {
    static int sample(const float *u, size_t n, float *out, void *user) {
        return guarded(user, [&] {
            for (size_t i = 0; i < n; i++) {
                render::Vector3f w = W::Sample({u[2 * i], u[2 * i + 1]});
                out[3 * i] = w.x, out[3 * i + 1] = w.y, out[3 * i + 2] = w.z;
            }
        });
    }
    static int pdf(const float *p, size_t n, float *out, void *user) {
        return guarded(user, [&] {
            for (size_t i = 0; i < n; i++) out[i] = W::Pdf({p[3 * i], p[3 * i + 1], p[3 * i + 2]});
        });
    }
    static int inverse(const float *p, size_t n, float *out, void *user) {
        return guarded(user, [&] {
            for (size_t i = 0; i < n; i++) {
                render::Point2f u = W::Inverse({p[3 * i], p[3 * i + 1], p[3 * i + 2]});
                out[2 * i] = u.x, out[2 * i + 1] = u.y;
            }
        });
    }
};

// Test warp W (directions on the upper hemisphere) with `samples` samples, in f32 precision.
template <class W>
Result test_sphere_warp(const char *name, uint64_t samples = 1000000) {
    Result r;
    mcv_config *cfg = nullptr;
    mcv_support *sup = nullptr;
    mcv_outcome *out = nullptr;
    Context ctx;
    mcv_warp w = MCV_WARP_INIT;  // every callback NULL, struct_size = sizeof(mcv_warp)
    w.name = name;
    w.user = &ctx;
    w.sample_f = SphereCallbacks<W>::sample;
    w.pdf_f = SphereCallbacks<W>::pdf;
    w.inverse_f = SphereCallbacks<W>::inverse;
    if (mcv_config_new(&cfg) != MCV_OK || mcv_config_set_samples(cfg, samples) != MCV_OK ||
        mcv_config_set_precision(cfg, MCV_F32) != MCV_OK ||
        mcv_support_new(MCV_SPHERE, &sup) != MCV_OK || mcv_support_add_hemisphere(sup) != MCV_OK ||
        mcv_test_warp(cfg, sup, &w, &out) != MCV_OK) {
        r.reason = std::string("mcverify: ") + mcv_last_error();
    } else {
        int accepted = 0;
        const char *reason = "";
        mcv_outcome_accepted(out, &accepted);
        mcv_outcome_p_value(out, &r.p_value);
        mcv_outcome_reason(out, &reason);
        r.accepted = accepted != 0;
        r.reason = reason;
        if (!ctx.error.empty()) r.reason += " [exception: " + ctx.error + "]";
    }
    mcv_outcome_free(out);
    mcv_support_free(sup);
    mcv_config_free(cfg);
    return r;
}

}  // namespace mcv

// ---- The renderer's tests ----------------------------------------------------------------------

struct CosineHemisphereWarp {
    static render::Vector3f Sample(render::Point2f u) { return render::SampleCosineHemisphere(u); }
    static float Pdf(render::Vector3f w) { return w.z >= 0 ? render::CosineHemispherePDF(w.z) : 0; }
    static render::Point2f Inverse(render::Vector3f w) {
        return render::InvertCosineHemisphereSample(w);
    }
};

// A planted bug: the PDF forgets the 1/pi.
struct ForgotInvPi : CosineHemisphereWarp {
    static float Pdf(render::Vector3f w) { return w.z >= 0 ? w.z : 0; }
};

// A PDF that throws (as code with assertions might): the test is rejected, nothing crashes.
struct ThrowingPdf : CosineHemisphereWarp {
    static float Pdf(render::Vector3f w) {
        if (w.z < 0.5f) throw std::domain_error("cosTheta below 0.5 not handled");
        return render::CosineHemispherePDF(w.z);
    }
};

static int failures = 0;

static void expect(bool ok, const char *test, const mcv::Result &r) {
    std::printf("%-24s %s  p = %.4g  %s\n", test, r.accepted ? "accepted" : "rejected", r.p_value,
                r.reason.c_str());
    if (!ok) {
        std::printf("  ^ unexpected verdict\n");
        failures++;
    }
}

int main() {
    // The library must be the one this header describes (its mcv_warp layout above all).
    if (mcv_abi_version() != MCV_ABI_VERSION) {
        std::printf("libmcverify has ABI %d, mcverify.h %d: rebuild against one version\n",
                    mcv_abi_version(), MCV_ABI_VERSION);
        return EXIT_FAILURE;
    }
    mcv::Result good = mcv::test_sphere_warp<CosineHemisphereWarp>("pbrt_cosine_hemisphere");
    expect(good.accepted, "CosineHemisphere", good);

    mcv::Result bug = mcv::test_sphere_warp<ForgotInvPi>("pbrt_cosine_forgot_inv_pi");
    // Caught by the pointwise Jacobian check (pdf * |det DT| = pi, not 1) before the integral.
    expect(!bug.accepted && bug.reason.find("not 1") != std::string::npos, "ForgotInvPi", bug);

    mcv::Result thrown = mcv::test_sphere_warp<ThrowingPdf>("pbrt_cosine_throwing_pdf");
    expect(!thrown.accepted && thrown.reason.find("pdf_f callback") != std::string::npos &&
               thrown.reason.find("cosTheta below 0.5") != std::string::npos,
           "ThrowingPdf", thrown);

    if (failures) return EXIT_FAILURE;
    std::printf("all C++ example checks passed\n");
    return EXIT_SUCCESS;
}
