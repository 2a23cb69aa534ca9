// Binary checkpoint of the complete simulation state. Everything that influences later steps is
// saved, the neighbour list included, so that a restored run continues bit for bit.
#include <cstring>
#include <stdexcept>
#include <type_traits>

#include "dem/simulation.hpp"
#include "dem/thread_team.hpp"

namespace demlab::dem {

namespace {
constexpr std::uint64_t kMagic = 0x31544b43'4d454444ULL;  // "DDEMCKT1"
constexpr std::uint32_t kVersion = 1;

class Writer {
  public:
    template <class T>
    void pod(const T& v) {
        static_assert(std::is_trivially_copyable_v<T>);
        const auto* p = reinterpret_cast<const std::byte*>(&v);
        out_.insert(out_.end(), p, p + sizeof(T));
    }
    template <class T>
    void vec(const std::vector<T>& v) {
        pod(static_cast<std::uint64_t>(v.size()));
        const auto* p = reinterpret_cast<const std::byte*>(v.data());
        out_.insert(out_.end(), p, p + v.size() * sizeof(T));
    }
    std::vector<std::byte> take() { return std::move(out_); }

  private:
    std::vector<std::byte> out_;
};

class Reader {
  public:
    explicit Reader(std::span<const std::byte> in) : in_(in) {}
    template <class T>
    void pod(T& v) {
        need(sizeof(T));
        std::memcpy(&v, in_.data() + pos_, sizeof(T));
        pos_ += sizeof(T);
    }
    template <class T>
    void vec(std::vector<T>& v) {
        std::uint64_t n = 0;
        pod(n);
        if (n > (in_.size() - pos_) / sizeof(T)) throw std::runtime_error("checkpoint truncated");
        v.resize(n);
        std::memcpy(v.data(), in_.data() + pos_, n * sizeof(T));
        pos_ += n * sizeof(T);
    }
    bool done() const { return pos_ == in_.size(); }

  private:
    void need(std::size_t k) {
        if (in_.size() - pos_ < k) throw std::runtime_error("checkpoint truncated");
    }
    std::span<const std::byte> in_;
    std::size_t pos_ = 0;
};

}  // namespace

template <class IO, class Sim>
void checkpoint_fields(IO& io, Sim& s) {
    // The order is the format: append new fields at the end and bump kVersion.
    io.pod(s.cell_);
    io.pod(s.law_);
    io.pod(s.numerics_);
    io.pod(s.control_);
    io.pod(s.density_);
    io.vec(s.kin_);
    io.vec(s.mass_);
    io.vec(s.fx_);
    io.vec(s.fy_);
    io.vec(s.tq_);
    io.vec(s.theta_);
    io.vec(s.id_);
    io.vec(s.imx_);
    io.vec(s.imy_);
    io.vec(s.s0x_);
    io.vec(s.s0y_);
    io.vec(s.refx_);
    io.vec(s.refy_);
    io.vec(s.ref_theta_);
    io.vec(s.bx_);
    io.vec(s.by_);
    io.vec(s.row_start_);
    io.vec(s.pair_j_);
    io.vec(s.pair_ft_);
    io.vec(s.pair_slide_);
    io.vec(s.partner_start_);
    io.vec(s.partner_pair_);
    io.pod(s.stress_);
    io.pod(s.totals_);
    io.pod(s.lgrad_);
    io.pod(s.cell_at_rebuild_);
    io.pod(s.max_cutoff_);
    io.pod(s.r_max_);
    io.pod(s.step_max_disp2_);
    io.pod(s.steps_);
    io.pod(s.time_);
    io.pod(s.rebuilds_);
    io.pod(s.rebuild_pending_);
    io.pod(s.ref_cell_);
    io.vec(s.partner_);  // forces of the last evaluation: diagnostics right after a restore
}

std::vector<std::byte> Simulation::save_state() const {
    Writer w;
    w.pod(kMagic);
    w.pod(kVersion);
    checkpoint_fields(w, *this);
    return w.take();
}

Simulation Simulation::restore_state(std::span<const std::byte> bytes, int threads) {
    Reader r(bytes);
    std::uint64_t magic = 0;
    std::uint32_t version = 0;
    r.pod(magic);
    r.pod(version);
    if (magic != kMagic) throw std::runtime_error("not a demlab DEM checkpoint");
    if (version != kVersion)
        throw std::runtime_error("DEM checkpoint version " + std::to_string(version) +
                                 " is not supported (supports " + std::to_string(kVersion) + ")");
    Simulation s;
    checkpoint_fields(r, s);
    if (!r.done()) throw std::runtime_error("checkpoint has trailing bytes");
    s.block_sums_.assign(s.blocks(), BlockSums{});
    if (threads > 0) s.numerics_.threads = threads;  // results do not depend on it
    s.team_ = std::make_unique<ThreadTeam>(s.numerics_.threads);
    return s;
}

}  // namespace demlab::dem
