// Run-time choice of the pair kernel's instruction set.
#include "dem/pair_kernel.hpp"

#include <cstdlib>
#include <stdexcept>
#include <string>
#include <vector>

namespace demlab::dem::kernel {

namespace generic {
const KernelFn (&table())[kLawVariants][2][2];
const IntegrateFn (&integrate_table())[2][2];
const HatSumFn (&hat_sum_table())[2][2];
}  // namespace generic
#if DEMLAB_X86_KERNELS
namespace avx2 {
const KernelFn (&table())[kLawVariants][2][2];
const IntegrateFn (&integrate_table())[2][2];
const HatSumFn (&hat_sum_table())[2][2];
}  // namespace avx2
namespace avx512 {
const KernelFn (&table())[kLawVariants][2][2];
const IntegrateFn (&integrate_table())[2][2];
const HatSumFn (&hat_sum_table())[2][2];
}  // namespace avx512
#endif

namespace {
IsaKernels make(const char* name, const KernelFn (&t)[kLawVariants][2][2],
                const IntegrateFn (&integrate)[2][2], const HatSumFn (&hat)[2][2]) {
    IsaKernels k{name, {}, {}, {}};
    for (int v = 0; v < kLawVariants; ++v)
        for (int e = 0; e < 2; ++e)
            for (int f = 0; f < 2; ++f) k.fn[v][e][f] = t[v][e][f];
    for (int d = 0; d < 2; ++d)
        for (int b = 0; b < 2; ++b) k.integrate[d][b] = integrate[d][b];
    for (int t = 0; t < 2; ++t)
        for (int f = 0; f < 2; ++f) k.hat_sums[t][f] = hat[t][f];
    return k;
}

std::vector<IsaKernels> detect() {
    std::vector<IsaKernels> out;
#if DEMLAB_X86_KERNELS
    __builtin_cpu_init();
    // The avx512 kernel is compiled with F, DQ and VL (masked compares and 256-bit forms).
    if (__builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq") &&
        __builtin_cpu_supports("avx512vl"))
        out.push_back(
            make("avx512", avx512::table(), avx512::integrate_table(), avx512::hat_sum_table()));
    if (__builtin_cpu_supports("avx2"))
        out.push_back(make("avx2", avx2::table(), avx2::integrate_table(), avx2::hat_sum_table()));
#endif
    out.push_back(
        make("generic", generic::table(), generic::integrate_table(), generic::hat_sum_table()));
    return out;
}

const IsaKernels& choose() {
    const char* want = std::getenv("DEMLAB_ISA");
    if (want == nullptr || *want == '\0') return available_kernels().front();
    return kernels_named(want);
}
}  // namespace

const IsaKernels& kernels_named(std::string_view name) {
    const auto all = available_kernels();
    for (const IsaKernels& k : all)
        if (name == k.isa) return k;
    std::string names;
    for (const IsaKernels& k : all) names += (names.empty() ? "" : ", ") + std::string(k.isa);
    throw std::invalid_argument("DEMLAB_ISA='" + std::string(name) +
                                "' is not available on this CPU (allowed: " + names + ")");
}

std::span<const IsaKernels> available_kernels() {
    static const std::vector<IsaKernels> all = detect();
    return all;
}

const IsaKernels& selected_kernels() {
    static const IsaKernels& chosen = choose();
    return chosen;
}

LawVariant law_variant(bool damped, bool lammps) {
    return static_cast<LawVariant>((damped ? 1 : 0) + (lammps ? 2 : 0));
}

}  // namespace demlab::dem::kernel
