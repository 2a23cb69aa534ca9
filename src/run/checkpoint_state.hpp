#pragma once
// The bytes of a run's checkpoint state: the DEM state followed by the vectors of the loading, the
// body-force controller, the recorder and the run itself, each with its length.
#include <cstddef>
#include <vector>

namespace demlab::run {

struct UnpackedState {
    std::vector<std::byte> dem;
    std::vector<std::vector<double>> parts;
};

std::vector<std::byte> pack_state(const std::vector<std::byte>& dem,
                                  const std::vector<std::vector<double>>& parts);

/// Throws std::runtime_error("checkpoint state truncated") for bytes that end early.
UnpackedState unpack_state(const std::vector<std::byte>& bytes);

}  // namespace demlab::run
