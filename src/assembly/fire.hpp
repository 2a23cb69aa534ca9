#pragma once
// FIRE relaxation (Bitzek, Koskinen, Gähler, Moseler & Gumbsch, PRL 97, 170201, 2006) of a
// dem::Simulation towards static equilibrium.
//
// Why: a frictionless packing near jamming relaxes through avalanches, and Cundall's local damping
// (which removes energy in proportion to each particle's net force) hardly touches those soft,
// low-force modes: 1,000 disks took 190,000 steps after reaching p0 to bring the unbalanced force
// below 1e-4. FIRE keeps the velocities aligned with the forces, stops at once when the power
// turns negative and lengthens the step while it stays positive; the same relaxation took 10,000
// to 30,000 steps. It is a minimiser: used for preparation, never while an experiment is measured.

#include <cstdint>

#include "dem/simulation.hpp"

namespace demlab::assembly {

struct FireParams {
    int delay_steps = 5;         ///< N_min: positive-power steps before the step grows
    double grow = 1.1;           ///< f_inc
    double shrink = 0.5;         ///< f_dec
    double alpha_start = 0.1;    ///< mixing weight after a stop
    double alpha_decay = 0.99;   ///< f_alpha
    double max_step_factor = 4;  ///< dt_max / dt0 (also kept below half the critical step)
    double min_step_factor = 0.02;
};

/// While alive, drives `sim` with FIRE: local damping off, its own pre-integration hook, a time
/// step that adapts. The destructor restores the time step, the damping and clears the hook. `sim`
/// must not have a hook of its own (throws std::logic_error) and must outlive the scope.
class FireScope {
  public:
    explicit FireScope(dem::Simulation& sim, const FireParams& params = {});
    /// What a checkpoint keeps of a FIRE in progress (the simulation holds the rest: the time
    /// step, the damping it runs with).
    struct State {
        double dt0 = 0, dt_max = 0, dt_min = 0, damping0 = 0, dt = 0, alpha = 0;
        std::int32_t positive_steps = 0;
    };
    /// Goes on with the FIRE that `saved` was taken from, on a simulation restored from the same
    /// instant: the steps that follow are those the saved one would have made.
    FireScope(dem::Simulation& sim, const State& saved, const FireParams& params = {});
    ~FireScope();
    State state() const;
    FireScope(const FireScope&) = delete;
    FireScope& operator=(const FireScope&) = delete;

  private:
    void on_step(dem::Simulation& sim);

    dem::Simulation& sim_;
    FireParams params_;
    double dt0_, dt_max_, dt_min_, damping0_;
    double dt_, alpha_;
    std::int32_t positive_steps_ = 0;
};

}  // namespace demlab::assembly
