// test_model_vs_plant.cc — the firmware's generated arm model (dyn_model_gen.h, from
// tools/gen_model.py) against the plant itself: MuJoCo's joint-space inertia of sim/models/scara.xml
// (scara::Plant::link_inertia, mj_fullM) plus the drives' reflected rotor inertia
// (gear_ratio² · rotor_inertia of the plant's default parameters) must equal the firmware's B(q)
// (dyn_mass) at random configurations, within the Q7.24 rounding (asserted: 1e-6 kg·m²).
// This is the check that the model and the plant have not drifted apart.
#include <cmath>
#include <cstdio>
#include <random>

#include "plant.h"

extern "C" {
#include "dyn.h"
#include "dyn_model_gen.h"
#include "kin.h"
}

int main()
{
    try {
        const scara::PlantConfig pc = scara::PlantConfig::defaults();
        scara::Plant plant(pc, nullptr);
        const dyn_config_t d = dyn_model_default();
        double refl[2];
        for (int j = 0; j < 2; ++j)
            refl[j] = pc.drive[j].gear_ratio * pc.drive[j].gear_ratio * pc.drive[j].rotor_inertia;
        kin_config_t kc;
        kc.l1 = d.l1;
        kc.l2 = dyn_model_l2();
        kc.sing_s2 = 0;
        const double lsb = 1.0 / 16777216.0;
        if (std::fabs(kc.l1 * lsb - plant.geometry().l1) > 1e-7 ||
            std::fabs(kc.l2 * lsb - plant.geometry().l2) > 1e-7) {
            std::printf("FAIL: link lengths %.9g, %.9g m vs the plant's %.9g, %.9g m\n",
                        kc.l1 * lsb, kc.l2 * lsb, plant.geometry().l1, plant.geometry().l2);
            return 1;
        }
        std::mt19937_64 rng(42);
        std::uniform_real_distribution<double> u1(plant.geometry().q_min[0],
                                                  plant.geometry().q_max[0]);
        std::uniform_real_distribution<double> u2(plant.geometry().q_min[1],
                                                  plant.geometry().q_max[1]);
        double worst = 0, bmax = 0;
        for (int k = 0; k < 2000; ++k) {
            const double q[2] = {u1(rng), u2(rng)};
            double m[4];
            plant.link_inertia(q, m);
            kin_pose_t pose;
            const double turn = 4294967296.0 / (2 * M_PI);
            auto bang = [&](double a) {
                double t = std::fmod(a * turn, 4294967296.0);
                if (t < 0)
                    t += 4294967296.0;
                return static_cast<bang_t>(static_cast<uint64_t>(std::llround(t)) & 0xFFFFFFFFu);
            };
            kin_fk(&kc, bang(q[0]), bang(q[1]), &pose);
            q24_t b[2][2];
            dyn_mass(&d, pose.s2, pose.c2, b);
            for (int r = 0; r < 2; ++r)
                for (int c = 0; c < 2; ++c) {
                    const double mj = m[2 * r + c] + ((r == c) ? refl[r] : 0.0);
                    worst = std::fmax(worst, std::fabs(b[r][c] * lsb - mj));
                    bmax = std::fmax(bmax, std::fabs(mj));
                }
        }
        std::printf("model vs plant: max |B_firmware − (M_MuJoCo + k_r² I_rotor)| = %.2e kg·m² "
                    "over 2000 configurations (|B| up to %.3f kg·m²)\n",
                    worst, bmax);
        if (worst > 1e-6) {
            std::printf("FAIL: the generated model has drifted from the plant\n");
            return 1;
        }
        std::printf("test_model_vs_plant: passed\n");
        return 0;
    } catch (const std::exception &e) {
        std::printf("FAIL: %s\n", e.what());
        return 1;
    }
}
