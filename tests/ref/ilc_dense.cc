// ilc_dense.cc — host-only references for the ILC: dense fixed-point layout, double-precision
// literal sums, workpiece paths. See ilc_dense.h.
#include "ilc_dense.h"

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <vector>

namespace
{

constexpr double kPi = 3.14159265358979323846;

// ---------------------------------------------------------------- dense fixed-point reference
// Integer arithmetic written out from the equations (the definitions are those of ilc.h).

int64_t rshift_round(int64_t x, unsigned s)
{
    const uint64_t half = uint64_t(1) << (s - 1);
    if (x >= 0)
        return int64_t((uint64_t(x) + half) >> s);
    return -int64_t(((uint64_t(0) - uint64_t(x)) + half) >> s);
}

int32_t sat32(int64_t x)
{
    return x > INT32_MAX ? INT32_MAX : (x < INT32_MIN ? INT32_MIN : int32_t(x));
}

struct Cell {
    int32_t df = 0, e = 0;
    uint32_t w = 0;
};

void merge(Cell &a, int32_t df, int32_t e, uint32_t w)
{
    if (w == 0)
        return;
    const uint64_t total = uint64_t(a.w) + w;
    const int64_t f = int64_t((uint64_t(w) << 30) / total);
    a.df = sat32(int64_t(a.df) + rshift_round((int64_t(df) - a.df) * f, 30));
    a.e = sat32(int64_t(a.e) + rshift_round((int64_t(e) - a.e) * f, 30));
    a.w = total > UINT32_MAX ? UINT32_MAX : uint32_t(total);
}

// The learner's front end (lead L, Q-filter M), written out directly from its definition in
// ilc.h (ilc_front_push): direct weighted sums over the window, not running sums.
struct Tick {
    bang_t q2, thetar;
    int32_t u, e; // Q16, clamped to ±(2^23 − 1)
    bool v;
};

int32_t clamp23(int32_t x)
{
    const int32_t lim = (1 << 23) - 1;
    return x > lim ? lim : (x < -lim ? -lim : x);
}

int32_t div_round_ref(int64_t num, int64_t den)
{
    const int64_t q = num >= 0 ? (num + den / 2) / den : -((-num + den / 2) / den);
    return sat32(q);
}

// Σ h v x / Σ h v over ticks [c − (M−1), c + (M−1)] ∩ [0, n), h = M − |k|; x: 0 = u, 1 = e
int32_t window_mean(const std::vector<Tick> &h, int64_t c, int64_t m, int which)
{
    int64_t num = 0, den = 0;
    for (int64_t k = -(m - 1); k <= m - 1; ++k) {
        const int64_t i = c + k;
        if (i < 0 || i >= int64_t(h.size()) || !h[size_t(i)].v)
            continue;
        const int64_t wt = m - (k < 0 ? -k : k);
        num += wt * (which == 0 ? h[size_t(i)].u : h[size_t(i)].e);
        den += wt;
    }
    return den > 0 ? div_round_ref(num, den) : 0;
}

} // namespace

struct ilc_dense {
    ilc_config_t cfg;
    uint32_t rows, cols;
    std::vector<Cell> prev, cur;
    std::vector<Tick> hist; // every tick since the last front-end reset
};

extern "C" ilc_dense_t *ilc_dense_new(const ilc_config_t *cfg)
{
    auto *d = new ilc_dense;
    d->cfg = *cfg;
    d->rows = cfg->n1 + 2u; // ĩ + 1 can reach N1 + 1
    d->cols = cfg->n2;
    d->prev.assign(size_t(d->rows) * d->cols, Cell{});
    d->cur.assign(size_t(d->rows) * d->cols, Cell{});
    return d;
}

extern "C" void ilc_dense_free(ilc_dense_t *d)
{
    delete d;
}

extern "C" void ilc_dense_front_reset(ilc_dense_t *d)
{
    d->hist.clear();
}

// eqs. 7–11: the 4 cells (dense index) and their Q16 weights
static void dense_locate(const ilc_dense *d, bang_t q2, bang_t thetar, uint32_t idx[4],
                         uint32_t w[4])
{
    const ilc_config_t &c = d->cfg;
    // eq. 7 with the clamp, eqs. 8–9 (floor)
    const int64_t span = int64_t(c.q2_max) - c.q2_min;
    int64_t num = int64_t(int32_t(q2)) - c.q2_min; // q2 read as a signed angle
    num = num < 0 ? 0 : (num > span ? span : num);
    const uint64_t qt = (uint64_t(num) * c.n1 * 65536u) / uint64_t(span);
    const uint64_t tt = (uint64_t(thetar) * c.n2) >> 16;
    const uint32_t i = uint32_t(qt >> 16), fx = uint32_t(qt & 0xFFFF);
    const uint32_t j = uint32_t(tt >> 16), fy = uint32_t(tt & 0xFFFF);
    // eqs. 10–11
    uint32_t p[4];
    uint32_t psum = 0, best = 0;
    for (int a = 0; a < 2; ++a) {
        for (int b = 0; b < 2; ++b) {
            const int k = 2 * a + b;
            const int32_t dx = int32_t(a ? 65536u - fx : fx);
            const int32_t dy = int32_t(b ? 65536u - fy : fy);
            const uint32_t dist = uint32_t(fix_hypot(dx, dy));
            p[k] = dist < 65536u ? 65536u - dist : 0u;
            psum += p[k];
            if (p[k] > p[best])
                best = uint32_t(k);
            idx[k] = (i + uint32_t(a)) * d->cols + (j + uint32_t(b)) % c.n2;
        }
    }
    uint32_t wsum = 0;
    for (int k = 0; k < 4; ++k) {
        w[k] = uint32_t((uint64_t(p[k]) << 16) / psum);
        wsum += w[k];
    }
    w[best] += 65536u - wsum;
}

extern "C" q16_t ilc_dense_step(ilc_dense_t *d, bang_t q2, bang_t thetar, q16_t fn_meas, bool learn)
{
    const ilc_config_t &c = d->cfg;
    uint32_t w[4], idx[4];
    dense_locate(d, q2, thetar, idx, w);
    // eqs. 12–13: a zero weight adds nothing; an empty cell reads 0
    int64_t acc = 0;
    for (int k = 0; k < 4; ++k) {
        const Cell &cl = d->prev[idx[k]];
        if (w[k] == 0 || cl.w == 0)
            continue;
        const int32_t ge = sat32(rshift_round(int64_t(c.gain) * cl.e, 16));
        const int32_t r = sat32(int64_t(cl.df) + ge);
        acc += int64_t(w[k]) * r;
    }
    const int32_t d24 = int32_t(rshift_round(acc, 16));
    int32_t delta = int32_t(rshift_round(d24, 8));
    if (delta > c.corr_limit)
        delta = c.corr_limit;
    if (delta < -c.corr_limit)
        delta = -c.corr_limit;
    // eqs. 14–15
    const bool v = learn && fn_meas >= c.fn_contact_min;
    const int32_t err = sat32(int64_t(c.fn_nominal) - fn_meas);
    if (c.lead == 0 && c.qf_len <= 1) {
        if (v) {
            const int32_t e24 = sat32(int64_t(err) * 256);
            const int32_t df24 = delta * 256;
            for (int k = 0; k < 4; ++k)
                merge(d->cur[idx[k]], df24, e24, w[k]);
        }
        return delta;
    }
    // the front end: tick t enters the history; the sample for s = t − L − (M − 1)
    d->hist.push_back(Tick{q2, thetar, clamp23(delta), clamp23(err), v});
    const int64_t m = c.qf_len > 1 ? c.qf_len : 1, lead = c.lead;
    const int64_t t = int64_t(d->hist.size()) - 1, s = t - lead - (m - 1);
    if (s < 0 || !d->hist[size_t(s)].v || !d->hist[size_t(s + lead)].v)
        return delta;
    const int32_t df = window_mean(d->hist, s, m, 0);
    const int32_t e = window_mean(d->hist, s + lead, m, 1);
    uint32_t ws[4], is[4];
    dense_locate(d, d->hist[size_t(s)].q2, d->hist[size_t(s)].thetar, is, ws);
    for (int k = 0; k < 4; ++k)
        merge(d->cur[is[k]], sat32(int64_t(df) * 256), sat32(int64_t(e) * 256), ws[k]);
    return delta;
}

extern "C" void ilc_dense_end_repetition(ilc_dense_t *d, bool faulted)
{
    d->hist.clear();
    const uint32_t lam = uint32_t(d->cfg.lambda);
    for (size_t n = 0; n < d->prev.size(); ++n) {
        if (!faulted) {
            Cell next = d->prev[n];
            next.w = uint32_t((uint64_t(next.w) * lam + 32768u) >> 16);
            merge(next, d->cur[n].df, d->cur[n].e, d->cur[n].w);
            if (next.w == 0)
                next = Cell{};
            d->prev[n] = next;
        }
        d->cur[n] = Cell{};
    }
}

extern "C" ilc_cell_t ilc_dense_cell(const ilc_dense_t *d, uint32_t i, uint32_t j, bool prev)
{
    const Cell &c = (prev ? d->prev : d->cur)[size_t(i) * d->cols + j];
    ilc_cell_t out;
    out.df = c.df;
    out.e = c.e;
    out.w = c.w;
    return out;
}

extern "C" uint32_t ilc_dense_cells_used(const ilc_dense_t *d)
{
    uint32_t n = 0;
    for (const Cell &c : d->prev)
        n += c.w != 0;
    return n;
}

// ---------------------------------------------------------------- double-precision literal sums

struct SumCell {
    double df = 0, e = 0, w = 0;
};

struct SumTick {
    double q2, thetar, u, e;
    bool v;
};

struct ilc_sums {
    ilc_config_t cfg;
    double g, lambda, corr_limit;
    uint32_t rows, cols;
    std::vector<SumCell> prev, cur;
    std::vector<SumTick> hist; // the front end's ticks since its last reset
};

// eq. 7 in double: the continuous grid coordinates (q̃2 clamped to [0, N1], θ̃r in [0, N2))
static void sums_grid(const ilc_config_t &c, double q2, double thetar, double *qt, double *tt)
{
    const double q2min = double(c.q2_min) * kPi / 2147483648.0;
    const double q2max = double(c.q2_max) * kPi / 2147483648.0;
    const double q = (q2 - q2min) / (q2max - q2min) * c.n1;
    *qt = q < 0 ? 0 : (q > c.n1 ? c.n1 : q);
    double tr = std::fmod(thetar, 2 * kPi);
    if (tr < 0)
        tr += 2 * kPi;
    *tt = tr / (2 * kPi) * c.n2;
}

// the 4 cells (dense index) of (q2, θr) in radians
static void sums_cells(const ilc_sums *s, double q2, double thetar, size_t idx[4])
{
    const ilc_config_t &c = s->cfg;
    double qt, tt;
    sums_grid(c, q2, thetar, &qt, &tt);
    const uint32_t i = uint32_t(std::floor(qt)), j = uint32_t(std::floor(tt)) % c.n2;
    for (int a = 0; a < 2; ++a)
        for (int b = 0; b < 2; ++b)
            idx[2 * a + b] = size_t(i + a) * s->cols + (j + b) % c.n2;
}

// the Q-filter in double: Σ h v x / Σ h v, h = M − |k|, over the ticks that exist
static double sums_window(const std::vector<SumTick> &h, long c, long m, bool err)
{
    double num = 0, den = 0;
    for (long k = -(m - 1); k <= m - 1; ++k) {
        const long i = c + k;
        if (i < 0 || i >= long(h.size()) || !h[size_t(i)].v)
            continue;
        const double wt = double(m - std::labs(k));
        num += wt * (err ? h[size_t(i)].e : h[size_t(i)].u);
        den += wt;
    }
    return den > 0 ? num / den : 0.0;
}

extern "C" void ilc_sums_weights(const ilc_config_t *cfg, double q2, double thetar, double w[4])
{
    double qt, tt;
    sums_grid(*cfg, q2, thetar, &qt, &tt); // eq. 7
    const double i = std::floor(qt), j = std::floor(tt); // eqs. 8–9
    double p[4], sum = 0;
    for (int a = 0; a < 2; ++a)
        for (int b = 0; b < 2; ++b) {
            const double d = std::hypot(i + a - qt, j + b - tt); // eq. 10
            p[2 * a + b] = std::max(0.0, 1.0 - d);               // eq. 6
            sum += p[2 * a + b];
        }
    for (int k = 0; k < 4; ++k)
        w[k] = p[k] / sum; // eq. 11
}

extern "C" ilc_sums_t *ilc_sums_new(const ilc_config_t *cfg, double g, double lambda,
                                    double corr_limit)
{
    auto *s = new ilc_sums;
    s->cfg = *cfg;
    s->g = g;
    s->lambda = lambda;
    s->corr_limit = corr_limit;
    s->rows = cfg->n1 + 2u;
    s->cols = cfg->n2;
    s->prev.assign(size_t(s->rows) * s->cols, SumCell{});
    s->cur.assign(size_t(s->rows) * s->cols, SumCell{});
    return s;
}

extern "C" void ilc_sums_free(ilc_sums_t *s)
{
    delete s;
}

extern "C" double ilc_sums_step(ilc_sums_t *s, double q2, double thetar, double fn_nominal,
                                double fn_meas, bool learn)
{
    const ilc_config_t &c = s->cfg;
    double qt, tt;
    sums_grid(c, q2, thetar, &qt, &tt);
    const uint32_t i = uint32_t(std::floor(qt)), j = uint32_t(std::floor(tt)) % c.n2;
    double w[4];
    ilc_sums_weights(&c, q2, thetar, w);
    size_t idx[4];
    double delta = 0;
    for (int a = 0; a < 2; ++a)
        for (int b = 0; b < 2; ++b) {
            const int k = 2 * a + b;
            idx[k] = size_t(i + a) * s->cols + (j + b) % c.n2;
            const SumCell &cl = s->prev[idx[k]];
            if (cl.w > 0)
                delta += w[k] * (cl.df / cl.w + s->g * cl.e / cl.w); // eqs. 12–13
        }
    delta = std::max(-s->corr_limit, std::min(s->corr_limit, delta));
    const bool v = learn && fn_meas >= double(c.fn_contact_min) / 65536.0;
    if (c.lead != 0 || c.qf_len > 1) {
        // the front end: learn, for the position of tick s = t − L − (M − 1), the filtered
        // applied correction around s and the filtered error around s + L
        s->hist.push_back(SumTick{q2, thetar, delta, fn_nominal - fn_meas, v});
        const long m = c.qf_len > 1 ? long(c.qf_len) : 1L, lead = long(c.lead);
        const long t = long(s->hist.size()) - 1, k0 = t - lead - (m - 1);
        if (k0 >= 0 && s->hist[size_t(k0)].v && s->hist[size_t(k0 + lead)].v) {
            const double df = sums_window(s->hist, k0, m, false);
            const double e = sums_window(s->hist, k0 + lead, m, true);
            double ws[4];
            size_t is[4];
            ilc_sums_weights(&c, s->hist[size_t(k0)].q2, s->hist[size_t(k0)].thetar, ws);
            sums_cells(s, s->hist[size_t(k0)].q2, s->hist[size_t(k0)].thetar, is);
            for (int k = 0; k < 4; ++k) {
                s->cur[is[k]].df += ws[k] * df;
                s->cur[is[k]].e += ws[k] * e;
                s->cur[is[k]].w += ws[k];
            }
        }
        return delta;
    }
    if (v) {
        const double e = fn_nominal - fn_meas; // eq. 14
        for (int k = 0; k < 4; ++k) {          // eq. 15
            s->cur[idx[k]].df += w[k] * delta;
            s->cur[idx[k]].e += w[k] * e;
            s->cur[idx[k]].w += w[k];
        }
    }
    return delta;
}

extern "C" void ilc_sums_front_reset(ilc_sums_t *s)
{
    s->hist.clear();
}

extern "C" void ilc_sums_end_repetition(ilc_sums_t *s, bool faulted)
{
    s->hist.clear();
    // cur holds only this repetition's additions; the k-th sums are λ·(k−1)-th + additions
    for (size_t n = 0; n < s->prev.size(); ++n) {
        if (!faulted) {
            s->prev[n].df = s->lambda * s->prev[n].df + s->cur[n].df;
            s->prev[n].e = s->lambda * s->prev[n].e + s->cur[n].e;
            s->prev[n].w = s->lambda * s->prev[n].w + s->cur[n].w;
        }
        s->cur[n] = SumCell{};
    }
}

// ---------------------------------------------------------------- paths

namespace
{

constexpr double kL1 = 0.33, kL2 = 0.33, kProbe = 0.004;

uint64_t xorshift(uint64_t &s)
{
    s ^= s << 13;
    s ^= s >> 7;
    s ^= s << 17;
    return s;
}

double uniform(uint64_t &s)
{
    return double(xorshift(s) >> 11) * (1.0 / 9007199254740992.0);
}

struct Pt {
    double x, y;
};

// A dense outline (probe-centre path) and its outward normals.
struct Outline {
    std::vector<Pt> p;
    std::vector<double> nrm; // normal angle at each point
    bool closed;
};

// Convex polygon (CCW) offset by radius R: segments plus arcs at the vertices.
Outline rounded_polygon(const std::vector<Pt> &v, double R, Pt c, double rot)
{
    Outline o;
    o.closed = true;
    const size_t n = v.size();
    const double cr = std::cos(rot), sr = std::sin(rot);
    auto tf = [&](Pt a) { return Pt{c.x + cr * a.x - sr * a.y, c.y + sr * a.x + cr * a.y}; };
    for (size_t k = 0; k < n; ++k) {
        const Pt a = v[k], b = v[(k + 1) % n], nx = v[(k + 2) % n];
        const double ang = std::atan2(b.y - a.y, b.x - a.x) - kPi / 2; // outward of edge a→b
        const double ang2 = std::atan2(nx.y - b.y, nx.x - b.x) - kPi / 2;
        const double len = std::hypot(b.x - a.x, b.y - a.y);
        const int ns = int(len / 0.0001) + 1;
        for (int s = 0; s < ns; ++s) { // edge, offset by R
            const double t = double(s) / ns;
            o.p.push_back(tf(Pt{a.x + t * (b.x - a.x) + R * std::cos(ang),
                                a.y + t * (b.y - a.y) + R * std::sin(ang)}));
            o.nrm.push_back(ang + rot);
        }
        double da = ang2 - ang; // arc around vertex b
        while (da < 0)
            da += 2 * kPi;
        const int na = int(da * R / 0.0001) + 2;
        for (int s = 0; s < na; ++s) {
            const double t = ang + da * s / na;
            o.p.push_back(tf(Pt{b.x + R * std::cos(t), b.y + R * std::sin(t)}));
            o.nrm.push_back(t + rot);
        }
    }
    return o;
}

// Closed smooth outline r(φ) around c, CCW; normals from the tangent.
Outline smooth_outline(double r0, double a3, double a5, Pt c, double scale)
{
    Outline o;
    o.closed = true;
    const int n = 40000;
    std::vector<Pt> q(n);
    for (int k = 0; k < n; ++k) {
        const double ph = 2 * kPi * k / n;
        const double r = scale * r0 * (1 + a3 * std::sin(3 * ph) + a5 * std::cos(5 * ph + 0.7));
        q[k] = Pt{r * std::cos(ph), r * std::sin(ph)};
    }
    for (int k = 0; k < n; ++k) {
        const Pt a = q[(k + n - 1) % n], b = q[(k + 1) % n];
        const double nn = std::atan2(b.y - a.y, b.x - a.x) - kPi / 2;
        o.p.push_back(
            Pt{c.x + q[k].x + kProbe * std::cos(nn), c.y + q[k].y + kProbe * std::sin(nn)});
        o.nrm.push_back(nn);
    }
    return o;
}

Outline bar(Pt a, Pt b)
{
    Outline o;
    o.closed = false;
    const double nn = std::atan2(b.y - a.y, b.x - a.x) - kPi / 2; // the side facing right of a→b
    const double len = std::hypot(b.x - a.x, b.y - a.y);
    const int ns = int(len / 0.0001) + 1;
    for (int s = 0; s <= ns; ++s) {
        const double t = double(s) / ns;
        o.p.push_back(Pt{a.x + t * (b.x - a.x) + kProbe * std::cos(nn),
                         a.y + t * (b.y - a.y) + kProbe * std::sin(nn)});
        o.nrm.push_back(nn);
    }
    return o;
}

Outline outline_of(ilc_shape_t s, double k)
{
    switch (s) {
    case ILC_SHAPE_A_BAR300: return bar(Pt{0.42, -0.15 * k}, Pt{0.42, 0.15 * k});
    case ILC_SHAPE_B_BAR200: return bar(Pt{0.30, 0.05}, Pt{0.30 + 0.1414 * k, 0.05 + 0.1414 * k});
    case ILC_SHAPE_C_DISK90: return smooth_outline(0.045, 0, 0, Pt{0.45, 0.0}, k);
    case ILC_SHAPE_D_COMPLEX: return smooth_outline(0.055, 0.18, 0.08, Pt{0.40, -0.12}, k);
    case ILC_SHAPE_E_DIECAST: {
        std::vector<Pt> v{{0.03 * k, -0.035 * k},
                          {0.05 * k, 0.01 * k},
                          {0.0, 0.045 * k},
                          {-0.045 * k, 0.015 * k},
                          {-0.03 * k, -0.04 * k}};
        return rounded_polygon(v, 0.010 + kProbe, Pt{0.35, 0.18}, 0.2);
    }
    case ILC_SHAPE_F_RECT:
    default: {
        std::vector<Pt> v{{-0.06 * k, -0.04 * k},
                          {0.06 * k, -0.04 * k},
                          {0.06 * k, 0.04 * k},
                          {-0.06 * k, 0.04 * k}};
        return rounded_polygon(v, kProbe, Pt{0.42, 0.05}, 0.26);
    }
    }
}

} // namespace

extern "C" const char *ilc_shape_name(ilc_shape_t s)
{
    static const char *const names[] = {"A bar 300 mm", "B bar 200 mm", "C disk 90 mm",
                                        "D complex",    "E die-cast",   "F rectangle"};
    return unsigned(s) < ILC_SHAPE_COUNT ? names[s] : "?";
}

extern "C" double ilc_shape_speed(ilc_shape_t s)
{
    switch (s) {
    case ILC_SHAPE_C_DISK90:
    case ILC_SHAPE_E_DIECAST: return 0.010;
    case ILC_SHAPE_D_COMPLEX: return 0.020;
    default: return 0.030;
    }
}

extern "C" double ilc_ref_gauss(uint64_t *state)
{
    double u1 = uniform(*state), u2 = uniform(*state);
    if (u1 < 1e-300)
        u1 = 1e-300;
    return std::sqrt(-2 * std::log(u1)) * std::cos(2 * kPi * u2);
}

extern "C" ilc_path_t ilc_path_make(ilc_shape_t s, uint32_t rep_seed, double jitter_m,
                                    double theta_noise_rad, double length_scale)
{
    const Outline o = outline_of(s, length_scale);
    const size_t n = o.p.size();
    // cumulative arc length
    std::vector<double> cum(n + 1, 0.0);
    for (size_t k = 1; k <= n; ++k) {
        if (k == n && !o.closed) {
            cum[k] = cum[k - 1];
            break;
        }
        const Pt a = o.p[k - 1], b = o.p[k % n];
        cum[k] = cum[k - 1] + std::hypot(b.x - a.x, b.y - a.y);
    }
    const double total = o.closed ? cum[n] : cum[n - 1];
    uint64_t rng =
        0x9E3779B97F4A7C15ull ^ (uint64_t(rep_seed) * 0xD1B54A32D192ED03ull) ^ uint64_t(s);
    if (rng == 0)
        rng = 1;
    double speed = ilc_shape_speed(s), start = 0, ph1 = 0, ph2 = 0, a1 = 0, a2 = 0;
    if (rep_seed != 0) {
        speed *= 1.0 + 0.03 * (2 * uniform(rng) - 1);
        start = o.closed ? 0.003 * uniform(rng) : 0.0;
        ph1 = 2 * kPi * uniform(rng);
        ph2 = 2 * kPi * uniform(rng);
        a1 = jitter_m * (0.5 + 0.5 * uniform(rng));
        a2 = jitter_m * 0.5 * uniform(rng);
    }
    const double dt = 0.001;
    const size_t ns = size_t(total / (speed * dt));
    ilc_path_t p{};
    p.n = ns;
    p.length_m = total;
    p.x = static_cast<double *>(std::calloc(ns, sizeof(double)));
    p.y = static_cast<double *>(std::calloc(ns, sizeof(double)));
    p.theta = static_cast<double *>(std::calloc(ns, sizeof(double)));
    p.q1 = static_cast<double *>(std::calloc(ns, sizeof(double)));
    p.q2 = static_cast<double *>(std::calloc(ns, sizeof(double)));
    p.thetar = static_cast<double *>(std::calloc(ns, sizeof(double)));
    size_t seg = 0;
    for (size_t k = 0; k < ns; ++k) {
        double sl = start + speed * dt * double(k);
        if (o.closed)
            sl = std::fmod(sl, total);
        if (sl < cum[seg])
            seg = 0;
        while (seg + 1 < n && cum[seg + 1] <= sl)
            ++seg;
        const double t =
            (cum[seg + 1] > cum[seg]) ? (sl - cum[seg]) / (cum[seg + 1] - cum[seg]) : 0;
        const Pt a = o.p[seg], b = o.p[(seg + 1) % n];
        const double nn = o.nrm[seg];
        const double off = a1 * std::sin(2 * kPi * 3 * sl / total + ph1) +
                           a2 * std::sin(2 * kPi * 11 * sl / total + ph2);
        const double x = a.x + t * (b.x - a.x) + off * std::cos(nn);
        const double y = a.y + t * (b.y - a.y) + off * std::sin(nn);
        const double th = nn + (rep_seed != 0 ? theta_noise_rad * ilc_ref_gauss(&rng) : 0.0);
        const double c2 = (x * x + y * y - kL1 * kL1 - kL2 * kL2) / (2 * kL1 * kL2);
        const double q2 = std::acos(std::max(-1.0, std::min(1.0, c2)));
        const double q1 =
            std::atan2(y, x) - std::atan2(kL2 * std::sin(q2), kL1 + kL2 * std::cos(q2));
        p.x[k] = x;
        p.y[k] = y;
        p.theta[k] = th;
        p.q1[k] = q1;
        p.q2[k] = q2;
        p.thetar[k] = th - q1;
    }
    return p;
}

extern "C" void ilc_path_free(ilc_path_t *p)
{
    std::free(p->x);
    std::free(p->y);
    std::free(p->theta);
    std::free(p->q1);
    std::free(p->q2);
    std::free(p->thetar);
    *p = ilc_path_t{};
}
