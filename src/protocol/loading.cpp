#include "protocol/loading.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace demlab::protocol {

Loading::Loading(const LoadingParams& params, double l2_start)
    : params_(params), plan_(&series_plan(params.series)), l2_start_(l2_start) {
    if (!(params.rate > 0.0)) throw std::invalid_argument("loading.rate must be > 0");
    if (plan_->has_wave() && params.n < 1)
        throw std::invalid_argument("loading.n must be a positive integer");
    enter_stage(plan_->first_stage(params_));
}

double Loading::fraction() const {
    if (done_) return 1.0;
    return plan_->fraction(params_, state_, wave_number());
}

void Loading::enter_stage(int stage) {
    state_.stage = stage;
    state_.stage_time = 0.0;
    state_.lambda = 0.0;
    A_at_stage_ = state_.A;
    B_at_stage_ = state_.B;
    const StageRates r = plan_->stage_rates(params_, stage, wave_number());
    shear_rate_ = r.shear_rate;
    B_rate_ = r.B_rate;
    if (plan_->has_increment_stage() && stage == plan_->last_stage()) {
        inc_ = r.increment;
        state_.stage_duration = r.duration;
    }
}

void Loading::advance(double dt, double /*l2_now*/) {
    if (done_) return;
    state_.stage_time += dt;
    state_.A += shear_rate_ * dt;
    state_.B += B_rate_ * dt;
    state_.lambda = plan_->lambda(params_, state_, wave_number());
    if (reaches_end(state_.lambda, lambda_end())) {
        if (state_.stage < plan_->last_stage()) {
            enter_stage(state_.stage + 1);
        } else {
            done_ = true;
            shear_rate_ = 0.0;
            B_rate_ = 0.0;
        }
    }
}

void Loading::restart_increment() {
    if (!plan_->has_increment_stage() || state_.stage != plan_->last_stage() ||
        state_.stage_time != 0.0 || done_)
        throw std::logic_error("Loading::restart_increment: not at the start of an increment");
    enter_stage(state_.stage);
}

std::vector<double> Loading::save() const {
    return {static_cast<double>(state_.stage),
            done_ ? 1.0 : 0.0,
            state_.lambda,
            state_.A,
            state_.B,
            shear_rate_,
            B_rate_,
            state_.stage_time,
            state_.stage_duration,
            inc_.dA,
            inc_.dB,
            inc_.sin_theta,
            A_at_stage_,
            B_at_stage_,
            l2_start_};
}

void Loading::restore(std::span<const double> s) {
    if (s.size() != 15) throw std::runtime_error("loading checkpoint has the wrong size");
    state_.stage = static_cast<int>(s[0]);
    done_ = s[1] != 0.0;
    state_.lambda = s[2];
    state_.A = s[3];
    state_.B = s[4];
    shear_rate_ = s[5];
    B_rate_ = s[6];
    state_.stage_time = s[7];
    state_.stage_duration = s[8];
    inc_ = {s[9], s[10], s[11]};
    A_at_stage_ = s[12];
    B_at_stage_ = s[13];
    l2_start_ = s[14];
}

}  // namespace demlab::protocol
