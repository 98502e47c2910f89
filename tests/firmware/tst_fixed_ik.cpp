// The fixed-point IK of the servo-rate samples (firmware/core/fixed_ik.h) against the float IK the firmware uses
// otherwise.
//
// Its primitives exactly (against 64-bit products and double rounding), then millions of IK samples
// 8 ms apart along random straight moves (accelerating from rest to 0.5..100 mm/s, anywhere in
// the prototype's workspace) compared with the float IK of Firmware::columnIk (the same float
// operations) and with the exact value (double): the largest difference in counts is printed and
// bounded.
#include "firmware/core/fixed_ik.h"
#include "firmware/core/settings.h"

#include <QtTest>

#include <cmath>
#include <cstring>
#include <random>

namespace fik = delta::fw::fik;

namespace {

// Firmware::toQRaw.
int32_t toQRaw(float q) {
    uint32_t bits;
    std::memcpy(&bits, &q, sizeof bits);
    return static_cast<int32_t>((bits >> 31) != 0 ? q - 0.5f : q + 0.5f);
}

struct FloatColumn {
    float cx, cy, link, height, countsQ;
};

// Firmware::columnIk: the same float operations.
bool floatIk(const FloatColumn& k, const float cart[3], int32_t& targetQ, float& root) {
    const float dx = cart[0] - k.cx;
    const float dy = cart[1] - k.cy;
    const float radicand = k.link * k.link - (dx * dx + dy * dy);
    if (!(radicand >= 0.0f))
        return false;
    root = sqrtf(radicand);
    const float drop = k.height - root - cart[2];
    targetQ = toQRaw(drop * k.countsQ);
    return true;
}

double exactIk(const FloatColumn& k, const float cart[3]) {
    const double dx = double(cart[0]) - k.cx, dy = double(cart[1]) - k.cy;
    const double drop = double(k.height) - std::sqrt(double(k.link) * k.link - dx * dx - dy * dy) - cart[2];
    return drop * double(k.countsQ);
}

} // namespace

class TstFixedIk : public QObject {
    Q_OBJECT

private slots:
    void primitives() {
        std::mt19937 rng(1);
        for (uint32_t a : {0u, 1u, 255u, 256u, 65535u, 65536u, 0xFFFFFFu, 0x800000u, 0x7FFFFFu}) {
            QCOMPARE(fik::sqQ16(a), uint32_t((uint64_t(a) * a) >> 16));
            QCOMPARE(fik::sqQ16C(a), uint32_t((uint64_t(a) * a) >> 16));
        }
        for (int i = 0; i < 2000000; ++i) {
            const uint32_t a = rng() & 0xFFFFFFu;
            QCOMPARE(fik::sqQ16C(a), uint32_t((uint64_t(a) * a) >> 16));
            const int32_t x = int32_t(rng());
            const uint16_t b = uint16_t(rng());
            const int64_t p = int64_t(x) * b;
            const int32_t floorShift = int32_t(p >= 0 ? p / 65536 : -((-p + 65535) / 65536));
            QCOMPARE(fik::mulQ16C(x, b), floorShift);
        }
    }

    void toQ16() {
        std::mt19937 rng(2);
        std::uniform_real_distribution<float> mant(1.0f, 2.0f);
        std::uniform_int_distribution<int> expo(-30, 14);
        int32_t q = 0;
        for (int i = 0; i < 2000000; ++i) {
            float v = std::ldexp(mant(rng), expo(rng)) * ((rng() & 1) ? -1.0f : 1.0f);
            if (i % 7 == 0)
                v = std::round(v * 65536.0f * 2.0f) / 131072.0f; // halves exactly
            const double s = double(v) * 65536.0;
            if (std::fabs(v) >= 16384.0f) {
                QVERIFY(!fik::toQ16(v, q));
                continue;
            }
            QVERIFY(fik::toQ16(v, q));
            const int64_t want = int64_t(s >= 0 ? std::floor(s + 0.5) : -std::floor(-s + 0.5));
            QCOMPARE(int64_t(q), want);
        }
        QVERIFY(fik::toQ16(0.0f, q) && q == 0);
        QVERIFY(!fik::toQ16(INFINITY, q));
        QVERIFY(!fik::toQ16(NAN, q));
    }

    // Moves sampled every 8 ms (IK divider 8 at 1 kHz) as Firmware::tickRun does: the first sample
    // of a move by the float IK (the history's seed), the others in fixed point.
    void trajectories() {
        delta::fw::Settings s;
        delta::fw::defaultSettings(s);
        FloatColumn fc[3];
        fik::Column kc[3];
        for (int c = 0; c < 3; ++c) {
            const auto& col = s.column[c];
            fc[c] = {col.axisX, col.axisY, col.linkMm, col.heightMm, col.countsPerMm * 4096.0f};
            QVERIFY(fik::setColumn(kc[c], fc[c].cx, fc[c].cy, fc[c].height, fc[c].link, fc[c].countsQ));
        }
        std::mt19937 rng(3);
        std::uniform_real_distribution<float> u(0.0f, 1.0f);
        const float minRoot = 230.0f * std::cos(75.0f * 3.14159265f / 180.0f); // the tilt limit
        auto reachable = [&](const float p[3]) {
            for (int c = 0; c < 3; ++c) {
                const float dx = p[0] - fc[c].cx, dy = p[1] - fc[c].cy;
                const float r = fc[c].link * fc[c].link - dx * dx - dy * dy;
                if (!(r > minRoot * minRoot))
                    return false;
            }
            return true;
        };
        long samples = 0, fixedSamples = 0, fallbacks = 0, moves = 0;
        double maxVsFloat = 0, maxVsExact = 0, maxFloatVsExact = 0, sumVsFloat = 0;
        while (moves < 3000) {
            float a[3], b[3];
            for (float* p : {a, b}) {
                const float r = 140.0f * std::sqrt(u(rng)), th = 6.2831853f * u(rng);
                p[0] = r * std::cos(th);
                p[1] = r * std::sin(th);
                p[2] = 10.0f + 290.0f * u(rng);
            }
            if (!reachable(a) || !reachable(b))
                continue;
            float d[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
            const float len = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
            if (len < 1.0f)
                continue;
            const float speed = 0.5f + 99.5f * u(rng) * u(rng), accel = 10.0f + 490.0f * u(rng);
            ++moves;
            fik::State st[3];
            bool hist[3] = {false, false, false};
            for (int k = 0;; ++k) {
                const float t = 0.008f * float(k);
                const float tAcc = speed / accel;
                float sMm = t < tAcc ? 0.5f * accel * t * t : 0.5f * accel * tAcc * tAcc + speed * (t - tAcc);
                if (sMm > len)
                    break;
                float cart[3];
                for (int i = 0; i < 3; ++i)
                    cart[i] = a[i] + d[i] / len * sMm;
                if (!reachable(cart))
                    break; // (checkPath refuses such a move)
                int32_t p[3];
                bool inRange = true;
                for (int i = 0; i < 3; ++i)
                    inRange = fik::toQ16(cart[i], p[i]) && inRange;
                QVERIFY(inRange);
                for (int c = 0; c < 3; ++c) {
                    int32_t qf = 0, q = 0;
                    float root = 0;
                    QVERIFY(floatIk(fc[c], cart, qf, root));
                    const double qe = exactIk(fc[c], cart);
                    ++samples;
                    maxFloatVsExact = std::max(maxFloatVsExact, std::fabs(qf - qe) / 4096.0);
                    if (hist[c] && fik::columnDrop(kc[c], st[c], p, q)) {
                        ++fixedSamples;
                        const double e = std::fabs(double(q - qf)) / 4096.0;
                        maxVsFloat = std::max(maxVsFloat, e);
                        sumVsFloat += e;
                        maxVsExact = std::max(maxVsExact, std::fabs(q - qe) / 4096.0);
                    } else {
                        if (hist[c])
                            ++fallbacks;
                        hist[c] = fik::seed(st[c], root);
                    }
                }
            }
        }
        qInfo("fixed-point IK: %ld moves, %ld column samples, %ld in fixed point, %ld fallbacks after the seed", moves,
              samples, fixedSamples, fallbacks);
        qInfo("largest difference from the float IK %.5f counts (mean %.6f); from the exact value %.5f counts "
              "(the float IK's own: %.5f)",
              maxVsFloat, sumVsFloat / double(fixedSamples), maxVsExact, maxFloatVsExact);
        QVERIFY(fixedSamples > samples * 9 / 10);
        QVERIFY(fallbacks < samples / 1000);
        QVERIFY(maxVsFloat < 0.01); // a hundredth of a count
        QVERIFY(maxVsExact < 0.01);
    }
};

QTEST_APPLESS_MAIN(TstFixedIk)
#include "tst_fixed_ik.moc"
