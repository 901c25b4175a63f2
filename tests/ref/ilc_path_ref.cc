// ilc_path_ref.cc — double-precision reference of the contour-position ILC (see the header).
#include "ilc_path_ref.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

struct ilcp_ref {
    ilcp_ref_cfg_t c;
    std::vector<double> x, y, a, esum, dprev;
    std::vector<int> cnt;
    std::vector<bool> has_d;
    int n = 0;
    int n_committed = 0;
    int cur = 0;
};

static void lay(ilcp_ref *r, double x, double y)
{
    r->x[r->n] = x;
    r->y[r->n] = y;
    r->a[r->n] = 0.0;
    r->esum[r->n] = 0.0;
    r->cnt[r->n] = 0;
    r->has_d[r->n] = false;
    r->n++;
}

ilcp_ref_t *ilcp_ref_new(const ilcp_ref_cfg_t *cfg)
{
    auto *r = new ilcp_ref;
    r->c = *cfg;
    const size_t m = (size_t)cfg->max_cells;
    r->x.assign(m, 0.0);
    r->y.assign(m, 0.0);
    r->a.assign(m, 0.0);
    r->esum.assign(m, 0.0);
    r->dprev.assign(m, 0.0);
    r->cnt.assign(m, 0);
    r->has_d.assign(m, false);
    return r;
}

void ilcp_ref_free(ilcp_ref_t *r)
{
    delete r;
}

void ilcp_ref_run_start(ilcp_ref_t *r)
{
    r->cur = 0;
}

// where the probe is; lays cells past the end; returns s or −1
static double locate(ilcp_ref *r, double px, double py)
{
    const ilcp_ref_cfg_t &c = r->c;
    if (r->n == 0) {
        lay(r, px, py);
        r->cur = 0;
        return 0.0;
    }
    const int n = r->n;
    const int lo = std::max(0, r->cur - c.window);
    const int hi = std::min(n - 1, r->cur + c.window);
    int best = lo;
    double bd = std::numeric_limits<double>::infinity();
    for (int i = lo; i <= hi; ++i) {
        const double d = std::hypot(px - r->x[i], py - r->y[i]);
        if (d < bd) {
            bd = d;
            best = i;
        }
    }
    // the nearest point at the window's edge (not an end of the path): the window moves there,
    // off path this tick; farther than tol there: lost (the tests do not get lost)
    if ((best == lo && lo > 0) || (best == hi && hi < n - 1)) {
        if (bd <= c.tol) {
            r->cur = best;
        }
        return -1.0;
    }
    auto dot = [&](int i, int j) {
        return (px - r->x[i]) * (r->x[j] - r->x[i]) + (py - r->y[i]) * (r->y[j] - r->y[i]);
    };
    if (best == n - 1 && (n == 1 || dot(n - 1, n - 2) <= 0.0)) {
        for (int k = 0; k < 1; ++k) { // one cell a tick, as the firmware
            const double dx = px - r->x[r->n - 1];
            const double dy = py - r->y[r->n - 1];
            const double d = std::hypot(dx, dy);
            if (d < c.cell) {
                break;
            }
            if (r->n >= c.max_cells) {
                r->cur = r->n - 1;
                return -1.0;
            }
            lay(r, r->x[r->n - 1] + dx * c.cell / d, r->y[r->n - 1] + dy * c.cell / d);
        }
        const int l = r->n - 1;
        r->cur = l;
        const double f = std::hypot(px - r->x[l], py - r->y[l]) / c.cell;
        return l + std::min(f, 65535.0 / 65536.0);
    }
    if (bd > c.tol) {
        return -1.0; // before the start, or lost (the tests do not get lost)
    }
    int j = best;
    double dt = dot(best, best + 1);
    if (dt < 0.0) {
        if (best == 0) {
            return -1.0;
        }
        j = best - 1;
        dt = dot(j, best);
    }
    const double seg2 = std::pow(r->x[j + 1] - r->x[j], 2) + std::pow(r->y[j + 1] - r->y[j], 2);
    const double f = std::clamp(dt / seg2, 0.0, 65535.0 / 65536.0);
    r->cur = best;
    return j + f;
}

double ilcp_ref_step(ilcp_ref_t *r, double x, double y, double fn, bool learn, double *s_out)
{
    const double s = locate(r, x, y);
    *s_out = s;
    if (s < 0.0) {
        return 0.0;
    }
    const int j = (int)std::floor(s);
    const double f = s - j;
    double u = 0.0;
    if (j < r->n_committed) {
        const double a0 = r->a[j];
        const double a1 = (j + 1 < r->n_committed) ? r->a[j + 1] : a0;
        u = std::clamp(a0 + (a1 - a0) * f, -r->c.corr_limit, r->c.corr_limit);
    }
    if (learn && fn >= r->c.fn_min && r->cnt[j] < 4095) {
        r->esum[j] += std::clamp(r->c.fn_nominal - fn, -128.0, 128.0);
        r->cnt[j]++;
    }
    return u;
}

void ilcp_ref_end(ilcp_ref_t *r, bool faulted)
{
    const ilcp_ref_cfg_t &c = r->c;
    if (faulted) {
        for (int i = 0; i < r->n; ++i) {
            r->esum[i] = 0.0;
            r->cnt[i] = 0;
        }
        r->n = r->n_committed;
        return;
    }
    const int n = r->n;
    std::vector<double> mean(n, 0.0), rr(n, 0.0);
    for (int i = 0; i < n; ++i) {
        mean[i] = (r->cnt[i] > 0) ? r->esum[i] / r->cnt[i] : 0.0;
    }
    const int li = (int)std::floor(c.lead);
    const double fr = c.lead - li;
    for (int i = 0; i < n; ++i) {
        double acc = 0.0, w = 0.0;
        const int i0 = i + li;
        if (i0 < n && r->cnt[i0] > 0 && fr < 1.0) {
            acc += (1.0 - fr) * mean[i0];
            w += 1.0 - fr;
        }
        if (fr > 0.0 && i0 + 1 < n && r->cnt[i0 + 1] > 0) {
            acc += fr * mean[i0 + 1];
            w += fr;
        }
        rr[i] = r->a[i];
        if (w > 0.0) {
            const double el = acc / w;
            const double d = el + r->a[i];
            double rho = 1.0;
            if (r->has_d[i] && c.rep_floor > 0.0) {
                const double den = std::max(std::fabs(d) + std::fabs(r->dprev[i]), c.rep_floor);
                rho = 1.0 - std::min(1.0, std::fabs(d - r->dprev[i]) / den);
            }
            rr[i] = r->a[i] + rho * c.gain * el;
            r->dprev[i] = d;
            r->has_d[i] = true;
        }
    }
    for (int i = 0; i < n; ++i) {
        double acc = 0.0, hs = 0.0;
        for (int k = 1 - c.qf_m; k < c.qf_m; ++k) {
            const int idx = i + k;
            if (idx < 0 || idx >= n) {
                continue;
            }
            const double h = c.qf_m - std::abs(k);
            acc += h * rr[idx];
            hs += h;
        }
        r->a[i] = std::clamp(acc / hs, -c.corr_limit, c.corr_limit);
        r->esum[i] = 0.0;
        r->cnt[i] = 0;
    }
    r->n_committed = n;
}

int ilcp_ref_cells(const ilcp_ref_t *r)
{
    return r->n;
}

double ilcp_ref_a(const ilcp_ref_t *r, int i)
{
    return r->a[(size_t)i];
}

void ilcp_ref_set_a(ilcp_ref_t *r, int i, double a)
{
    r->a[(size_t)i] = a;
}

double ilcp_ref_q_gain(int m, double f)
{
    const double pi = 3.14159265358979323846;
    if (std::fabs(std::sin(pi * f)) < 1e-15) {
        return 1.0;
    }
    const double h = std::sin(pi * f * m) / (m * std::sin(pi * f));
    return h * h;
}
