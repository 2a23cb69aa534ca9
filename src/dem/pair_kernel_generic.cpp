// The pair kernel compiled for the generic instruction set (its flags: src/dem/CMakeLists.txt).
#include "dem/pair_kernel.hpp"

namespace demlab::dem::kernel::generic {
namespace {
#include "dem/hat_sum_impl.hpp"
#include "dem/pair_kernel_impl.hpp"
}  // namespace

const KernelFn (&table())[kLawVariants][2][2] { return kKernelTable; }
const IntegrateFn (&integrate_table())[2][2] { return kIntegrateTable; }
const HatSumFn (&hat_sum_table())[2][2] { return kHatSumTable; }

}  // namespace demlab::dem::kernel::generic
