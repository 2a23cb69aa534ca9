// One body of the pair kernel, included by each pair_kernel_<isa>.cpp inside an anonymous
// namespace of its own (no include guard on purpose). Plain loops over arrays that the compiler
// vectorises for the target of the including file; see pair_kernel.hpp for why every target gives
// the same bits. Only builtins and local helpers: an inline template from a standard header
// (std::min) instantiated here with AVX flags could be the copy the linker keeps for the generic
// code too, and then run on a CPU without AVX.

// std::max / std::min exactly (same comparison, same operand returned on ties).
inline double max_of(double a, double b) { return (a < b) ? b : a; }
inline double min_of(double a, double b) { return (b < a) ? b : a; }
using Bits = unsigned long long;
static_assert(sizeof(Bits) == sizeof(double));
inline Bits max_bits(Bits a, Bits b) { return (a < b) ? b : a; }
inline Bits bits_of(double x) { return __builtin_bit_cast(Bits, x); }
inline double double_of(Bits b) { return __builtin_bit_cast(double, b); }

// Frictionless (mu = 0, the packings' compaction): the tangential spring carries no force, so
// its history, lever arms and torques are not computed; the forces and the contact mask are the
// bits of the frictional kernel at mu = 0 (which clamps every trial force to a zero of either
// sign), and every touching contact counts as at its (zero) Coulomb limit.
template <bool Damped, bool Lammps, bool EqualStiffness, bool Frictionless>
void contact_kernel(const LawConstants& c, const Gradient& L, const PairBatch& b) {
    const std::size_t n = b.n;
    const double* __restrict dxa = b.dx;
    const double* __restrict dya = b.dy;
    const double* __restrict ria = b.ri;
    const double* __restrict rja = b.rj;
    const double* __restrict dvxa = b.dvx;
    const double* __restrict dvya = b.dvy;
    const double* __restrict wia = b.wi;
    const double* __restrict wja = b.wj;
    const double* __restrict imsa = b.inv_mass_sum;
    double* __restrict fta = b.ft;
    double* __restrict fxa = b.fx;
    double* __restrict fya = b.fy;
    double* __restrict tia = b.ti;
    double* __restrict tja = b.tj;
    double* __restrict ona = b.on;
    double* __restrict sla = b.slide;
    double* __restrict k11a = b.k11;
    double* __restrict k22a = b.k22;
    double* __restrict k21a = b.k21;
    double* __restrict kisoa = b.kiso;
    // The arrays never overlap (one chunk's storage, and the history); GCC ignores __restrict on
    // local pointers, so say it to the vectoriser directly.
#pragma GCC ivdep
    for (std::size_t q = 0; q < n; ++q) {
        const double dx = dxa[q], dy = dya[q];
        const double d2 = dx * dx + dy * dy;
        const double dist = __builtin_sqrt(d2);
        const double inv = 1.0 / dist;
        const double rsum = ria[q] + rja[q];
        // A pair that does not touch gets zero force, and its history ends. Branch-free: about a
        // third of the listed pairs do not touch, an unpredictable branch for a scalar loop.
        const double on = d2 < rsum * rsum ? 1.0 : 0.0;
        const double nx = dx * inv, ny = dy * inv;
        const double overlap = rsum - dist;
        const double dvx = dvxa[q] + L.l11 * dx + L.l12 * dy;
        const double dvy = dvya[q] + L.l22 * dy;
        const double fn_spring = on * (c.kn * overlap);
        double fn = fn_spring;
        if constexpr (Damped) {
            const double vn = dvx * nx + dvy * ny;
            const double meff = 1.0 / imsa[q];
            if constexpr (Lammps) {
                fn -= on * (c.zeta * meff * vn);  // LAMMPS: gamma_n per unit effective mass
            } else {
                fn -= on * (2.0 * c.zeta * __builtin_sqrt(c.kn * meff) * vn);
            }
        }
        double cap;
        if constexpr (Lammps) {
            cap = c.mu * __builtin_fabs(fn);  // LAMMPS: the dashpot force counts, tension too
        } else {
            fn = max_of(fn, 0.0);
            cap = c.mu * fn_spring;  // elastic part only: no friction gain from approach speed
        }
        ona[q] = on;
        if constexpr (Frictionless) {
            fta[q] = 0.0;
            sla[q] = on;
            fxa[q] = -fn * nx;
            fya[q] = -fn * ny;
            tia[q] = 0.0;
            tja[q] = 0.0;
        } else {
            // Lever arms to the contact point: li + lj = dist makes rigid rotation slip-free.
            const double li = ria[q] - 0.5 * overlap, lj = rja[q] - 0.5 * overlap;
            const double vt = dvy * nx - dvx * ny - (li * wia[q] + lj * wja[q]);
            const double trial = on * (fta[q] + c.kt * vt * c.dt);
            const double ft = min_of(max_of(trial, -cap), cap);
            fta[q] = ft;
            sla[q] = (trial > cap) | (trial < -cap) ? 1.0 : 0.0;
            // Force on i: normal push away from j, tangential along t = (-ny, nx).
            fxa[q] = -fn * nx - ft * ny;
            fya[q] = -fn * ny + ft * nx;
            tia[q] = li * ft;
            tja[q] = lj * ft;
        }
        if constexpr (!EqualStiffness) {
            const double ny2 = ny * ny, nx2 = nx * nx;
            k11a[q] = on * (dx * dx * (c.kn * nx2 + c.kt * ny2));
            k22a[q] = on * (dy * dy * (c.kn * ny2 + c.kt * nx2));
            k21a[q] = on * (dy * dy * (c.kn * nx2 + c.kt * ny2));
            kisoa[q] = on * (c.kn * d2);
        }
    }
}

// sign as -1, 0, +1 without branches.
inline double sign_of(double a) { return static_cast<double>((a > 0.0) - (a < 0.0)); }

template <bool Damped, bool Body>
DisplacementPeaks integrate_kernel(const StepConstants& c, const ParticleBatch& b) {
    const std::size_t n = b.n;
    const double dt = c.dt, lambda = c.lambda;
    const double inv_l1 = 1.0 / c.l1, inv_l2 = 1.0 / c.l2;
    const double l1n = c.l1, l2n = c.l2, offn = c.offset;
    double* __restrict kin = b.kin;
    double* __restrict fxa = b.fx;
    double* __restrict fya = b.fy;
    double* __restrict tqa = b.tq;
    const double* __restrict bxa = b.bx;
    const double* __restrict bya = b.by;
    double* __restrict theta = b.theta;
    double* __restrict touching = b.touching;
    const double* __restrict s0x = b.s0x;
    const double* __restrict s0y = b.s0y;
    double* __restrict disp2 = b.disp2;
#pragma GCC ivdep
    for (std::size_t i = 0; i < n; ++i) {
        double* k = kin + kKinStride * i;
        double fx = fxa[i], fy = fya[i], t = tqa[i];
        if constexpr (Body) {
            // Before the body force: a particle no contact touches gets exactly zero here.
            touching[i] = (fx != 0.0) | (fy != 0.0) ? 1.0 : 0.0;
            fx += bxa[i];
            fy += bya[i];
        }
        // Kept: the net force of the step (unbalanced-force diagnostics).
        fxa[i] = fx;
        fya[i] = fy;
        tqa[i] = t;
        const double inv_m = k[6], inv_i = k[7];
        double vx = k[2], vy = k[3], w = k[4];
        if constexpr (Damped) {
            // Cundall local damping on the net force, judged with the on-step velocity estimate:
            // F - lambda |F| sgn(v) = F (1 - lambda sgn(F v)).
            const double vxh = vx + 0.5 * dt * fx * inv_m;
            const double vyh = vy + 0.5 * dt * fy * inv_m;
            const double wh = w + 0.5 * dt * t * inv_i;
            fx *= 1.0 - lambda * sign_of(fx * vxh);
            fy *= 1.0 - lambda * sign_of(fy * vyh);
            t *= 1.0 - lambda * sign_of(t * wh);
        }
        vx += dt * fx * inv_m;
        vy += dt * fy * inv_m;
        w += dt * t * inv_i;
        k[2] = vx;
        k[3] = vy;
        k[4] = w;
        const double dsy = vy * dt * inv_l2;
        const double dsx = (vx * dt - offn * dsy) * inv_l1;
        const double sx = k[0] + dsx, sy = k[1] + dsy;
        k[0] = sx;
        k[1] = sy;
        theta[i] += w * dt;
        const double ux = sx - s0x[i], uy = sy - s0y[i];
        const double dx = l1n * ux + offn * uy, dy = l2n * uy;
        disp2[i] = dx * dx + dy * dy;
    }
    // Apart, so that the loop above vectorises. A floating-point max reduction does not (it
    // would need -ffinite-math-only); squared displacements are >= 0, and non-negative doubles
    // order like their bit patterns as unsigned integers, whose max reductions do vectorise.
    Bits top = 0;
    for (std::size_t i = 0; i < n; ++i) top = max_bits(top, bits_of(disp2[i]));
    Bits second = 0, at_top = 0;  // in two loops, written so that each vectorises
    for (std::size_t i = 0; i < n; ++i) {
        const Bits d = bits_of(disp2[i]);
        second = max_bits(second, d & (Bits{0} - static_cast<Bits>(d < top)));  // d < top ? d : 0
    }
    for (std::size_t i = 0; i < n; ++i) at_top += bits_of(disp2[i]) == top ? 1 : 0;
    return {double_of(top), double_of(at_top > 1 ? top : second)};
}

constexpr IntegrateFn kIntegrateTable[2][2] = {
    {&integrate_kernel<false, false>, &integrate_kernel<false, true>},
    {&integrate_kernel<true, false>, &integrate_kernel<true, true>},
};

// [law variant][kt == kn ? 1 : 0][mu == 0 ? 1 : 0]
constexpr KernelFn kKernelTable[kLawVariants][2][2] = {
    {{&contact_kernel<false, false, false, false>, &contact_kernel<false, false, false, true>},
     {&contact_kernel<false, false, true, false>, &contact_kernel<false, false, true, true>}},
    {{&contact_kernel<true, false, false, false>, &contact_kernel<true, false, false, true>},
     {&contact_kernel<true, false, true, false>, &contact_kernel<true, false, true, true>}},
    {{&contact_kernel<false, true, false, false>, &contact_kernel<false, true, false, true>},
     {&contact_kernel<false, true, true, false>, &contact_kernel<false, true, true, true>}},
    {{&contact_kernel<true, true, false, false>, &contact_kernel<true, true, false, true>},
     {&contact_kernel<true, true, true, false>, &contact_kernel<true, true, true, true>}},
};
