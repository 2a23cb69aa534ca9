// Binary checkpoint of the complete simulation state. Everything that influences later steps is
// saved, the neighbour list included, so that a restored run continues bit for bit.
#include <cstring>
#include <stdexcept>
#include <string>
#include <type_traits>

#include "dem/simulation.hpp"
#include "dem/thread_team.hpp"

namespace demlab::dem {

namespace {
constexpr std::uint64_t kMagic = 0x31544b43'4d454444ULL;  // "DDEMCKT1"
// v3 appends which particles were in contact (body forces only); v2 states still restore.
constexpr std::uint32_t kVersion = 3;
constexpr std::uint32_t kOldestVersion = 2;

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
        prefix(v, v.size());
    }
    /// The first n entries of v, read back by Reader::prefix as a vector of n.
    template <class T>
    void prefix(const std::vector<T>& v, std::size_t n) {
        pod(static_cast<std::uint64_t>(n));
        const auto* p = reinterpret_cast<const std::byte*>(v.data());
        out_.insert(out_.end(), p, p + n * sizeof(T));
    }
    // bool and enums travel as bytes: a reader must be able to refuse values they cannot hold.
    void flag(const bool& b) { pod(static_cast<std::uint8_t>(b ? 1 : 0)); }
    void mode(const AxisMode& m) { pod(static_cast<std::uint8_t>(m)); }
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
        if (n != 0) std::memcpy(v.data(), in_.data() + pos_, n * sizeof(T));  // data() may be null
        pos_ += n * sizeof(T);
    }
    template <class T>
    void prefix(std::vector<T>& v, std::size_t /*n: checked with the other sizes*/) {
        vec(v);
    }
    void flag(bool& b) {
        std::uint8_t v = 0;
        pod(v);
        if (v > 1) throw std::runtime_error("checkpoint corrupt: bad flag");
        b = v == 1;
    }
    void mode(AxisMode& m) {
        std::uint8_t v = 0;
        pod(v);
        if (v > static_cast<std::uint8_t>(AxisMode::stress))
            throw std::runtime_error("checkpoint corrupt: bad axis mode");
        m = static_cast<AxisMode>(v);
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
void checkpoint_fields(IO& io, Sim& s, std::uint32_t version) {
    // The order is the format: append new fields at the end and bump kVersion.
    // Structs written whole are part of it too: a field added to one of them made every stored
    // packing unreadable, and the runner then silently generated them again.
    static_assert(sizeof(Simulation::BlockSums) == 9 * sizeof(double), "totals_: layout change");
    static_assert(sizeof(Stress) == 4 * sizeof(double), "stress_: layout change");
    static_assert(sizeof(VelocityGradient) == 3 * sizeof(double), "lgrad_: layout change");
    static_assert(sizeof(Cell) == 3 * sizeof(double) + sizeof(long), "cell_: layout change");
    io.pod(s.cell_);
    ContactLaw::for_each_field(s.law_, [&io](auto& field) {
        if constexpr (std::is_same_v<std::remove_cvref_t<decltype(field)>, bool>)
            io.flag(field);
        else
            io.pod(field);
    });
    io.pod(s.numerics_.dt);
    io.pod(s.numerics_.local_damping);
    io.pod(s.numerics_.skin);
    io.pod(s.numerics_.threads);
    auto& c = s.control_;
    io.mode(c.mode11);
    io.mode(c.mode22);
    io.flag(c.isotropic);
    io.pod(c.target11);
    io.pod(c.target22);
    io.pod(c.rate11);
    io.pod(c.rate22);
    io.pod(c.shear_rate);
    io.mode(c.shear_mode);
    io.pod(c.target21);
    io.pod(c.gain);
    io.pod(c.max_rate);
    io.pod(s.density_);
    io.vec(s.kin_);
    io.vec(s.mass_);
    // The forces without the threads' gather slots (index_partner_rows adds those back).
    io.prefix(s.fx_, s.kin_.size());
    io.prefix(s.fy_, s.kin_.size());
    io.prefix(s.tq_, s.kin_.size());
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
    io.flag(s.rebuild_pending_);
    io.pod(s.ref_cell_);
    io.vec(s.partner_);  // forces of the last evaluation: diagnostics right after a restore
    if (version >= 3) io.vec(s.touching_);
}

std::vector<std::byte> Simulation::save_state() const {
    Writer w;
    w.pod(kMagic);
    w.pod(kVersion);
    checkpoint_fields(w, *this, kVersion);
    return w.take();
}

Simulation Simulation::restore_state(std::span<const std::byte> bytes, int threads) {
    Reader r(bytes);
    std::uint64_t magic = 0;
    std::uint32_t version = 0;
    r.pod(magic);
    r.pod(version);
    if (magic != kMagic) throw std::runtime_error("not a demlab DEM checkpoint");
    if (version < kOldestVersion || version > kVersion)
        throw std::runtime_error("DEM checkpoint version " + std::to_string(version) +
                                 " is not supported (supports " + std::to_string(kOldestVersion) +
                                 " to " + std::to_string(kVersion) + ")");
    Simulation s;
    checkpoint_fields(r, s, version);
    if (version < 3 && !s.bx_.empty()) s.touching_.assign(s.bx_.size(), 1.0);  // as enabled
    if (!r.done()) throw std::runtime_error("checkpoint has trailing bytes");
    // Structural checks: a corrupt file must be refused, not indexed out of bounds.
    const std::size_t n = s.kin_.size();
    auto bad = [](const char* what) {
        throw std::runtime_error(std::string("checkpoint corrupt: ") + what);
    };
    for (const auto* v : {&s.mass_, &s.fx_, &s.fy_, &s.tq_, &s.theta_, &s.s0x_, &s.s0y_, &s.refx_,
                          &s.refy_, &s.ref_theta_})
        if (v->size() != n) bad("per-particle array size");
    if (s.id_.size() != n || s.imx_.size() != n || s.imy_.size() != n)
        bad("per-particle array size");
    {
        // The ids are a permutation of 0 .. n-1: a rebuild files the contact history by id.
        std::vector<std::uint8_t> seen(n, 0);
        for (const std::int32_t id : s.id_) {
            if (id < 0 || static_cast<std::size_t>(id) >= n || seen[static_cast<std::size_t>(id)])
                bad("particle ids");
            seen[static_cast<std::size_t>(id)] = 1;
        }
    }
    if (!s.bx_.empty() && (s.bx_.size() != n || s.by_.size() != n || s.touching_.size() != n))
        bad("body force size");
    if (s.row_start_.size() != n + 1 || s.partner_start_.size() != n + 1)
        bad("neighbour list size");
    const std::size_t np = s.pair_j_.size();
    if (s.pair_ft_.size() != np || s.pair_slide_.size() != np || s.partner_pair_.size() != np ||
        s.partner_.size() != np)
        bad("pair array size");
    for (std::size_t i = 0; i < n; ++i)
        if (s.row_start_[i] > s.row_start_[i + 1] || s.partner_start_[i] > s.partner_start_[i + 1])
            bad("list order");
    if (static_cast<std::size_t>(s.row_start_[n]) != np ||
        static_cast<std::size_t>(s.partner_start_[n]) != np || s.row_start_[0] != 0 ||
        s.partner_start_[0] != 0)
        bad("list bounds");
    for (const auto& pt : s.pair_j_)
        if (pt.j < 0 || static_cast<std::size_t>(pt.j) >= n) bad("pair index");
    for (auto q : s.partner_pair_)
        if (q < 0 || static_cast<std::size_t>(q) >= np) bad("partner index");
    if (s.numerics_.threads < 1 || s.numerics_.threads > 256) bad("thread count");
    if (threads > 0) s.numerics_.threads = threads;  // results do not depend on it
    s.index_partner_rows();  // (which particles need the gather depends on it)
    s.block_sums_.assign(s.blocks(), BlockSums{});
    s.block_second_disp2_.assign(s.blocks(), 0.0);
    s.team_ = std::make_unique<ThreadTeam>(s.numerics_.threads);
    return s;
}

}  // namespace demlab::dem
