#include "protocol/loading.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace demlab::protocol {

Increment series_iv_increment(const LoadingParams& p, double k) {
    // At level x2 with theta = k x2 - phi: dgamma = dA - dB k sin, dgamma' = -dB k^2 cos,
    // dgamma'' = dB k^3 sin.
    Increment inc;
    const double s = p.size;
    switch (p.condition) {
        case 1:  // dgamma alone: uniform
            inc = {p.sign * s, 0.0, 0.0};
            break;
        case 2:  // |dgamma'| alone, read where sin = 0 (dgamma = dA = 0, dgamma'' = 0)
            inc = {0.0, s / (k * k), 0.0};
            break;
        case 3:  // dgamma'' alone, read where sin = 1 and cos = 0 (dgamma = dA - dB k = 0)
            inc.dB = p.sign * s / (k * k * k);
            inc.dA = inc.dB * k;
            inc.sin_theta = 1.0;
            break;
        case 4:  // dgamma > 0 with |dgamma'| = r dgamma, read where sin = 0
            inc = {s, p.gradient_ratio * s / (k * k), 0.0};
            break;
        case 5:  // dgamma < 0 with |dgamma'| = r |dgamma|
            inc = {-s, p.gradient_ratio * s / (k * k), 0.0};
            break;
        default:
            throw std::invalid_argument("loading.condition must be 1..5");
    }
    return inc;
}

ReadingIncrement reading_increment(const LoadingParams& p) {
    // At a reading level sin(theta) = s: dgamma = dA - dB k s, |dgamma'| = |dB| k^2 |cos|,
    // dgamma'' = dB k^3 s; with k = 1 the increment's own units are D50's.
    const Increment inc = series_iv_increment(p, 1.0);
    const double s = inc.sin_theta, c = std::sqrt(std::max(0.0, 1.0 - s * s));
    return {inc.dA - inc.dB * s, std::abs(inc.dB) * c, inc.dB * s};
}

bool on_reading_level(double theta, double sin_theta, double half_width) {
    const double level = std::asin(sin_theta);  // and pi - level
    const double distance = std::min(std::abs(std::remainder(theta - level, 2.0 * M_PI)),
                                     std::abs(std::remainder(theta - (M_PI - level), 2.0 * M_PI)));
    return distance < half_width * (1.0 + 1e-9);  // both slices of a level that falls between two
}

double Increment::peak_strain(double k) const { return std::abs(dA) + std::abs(dB) * k; }

Loading::Loading(const LoadingParams& params, double l2_start)
    : params_(params), l2_start_(l2_start) {
    if (!(params.rate > 0.0)) throw std::invalid_argument("loading.rate must be > 0");
    if ((params.series == Series::III || params.series == Series::IV) && params.n < 1)
        throw std::invalid_argument("loading.n must be a positive integer");
    enter_stage(params.series == Series::IV && params.gamma_o <= 0.0 ? 1 : 0);
}

double Loading::lambda_end() const {
    if (params_.series == Series::IV) return stage_ == 0 ? params_.gamma_o : 1.0;
    return params_.gamma_max;
}

double Loading::duration() const {
    // A hold lasts as long as its condition's increment.
    const double inc =
        params_.series == Series::IV ? increment().peak_strain(wave_number()) / params_.rate : 0.0;
    if (params_.series == Series::IV) return params_.gamma_o / params_.rate + inc;
    return params_.gamma_max / params_.rate;
}

double Loading::fraction() const {
    if (done_) return 1.0;
    if (params_.series == Series::IV) {
        const double t0 = params_.gamma_o / params_.rate;
        const double t = stage_ == 0 ? lambda_ / params_.rate : t0 + stage_time_;
        return std::min(1.0, t / duration());
    }
    return std::min(1.0, lambda_ / params_.gamma_max);
}

void Loading::enter_stage(int stage) {
    stage_ = stage;
    stage_time_ = 0.0;
    lambda_ = 0.0;
    A_at_stage_ = A_;
    B_at_stage_ = B_;
    const double k = wave_number();
    switch (params_.series) {
        case Series::I:
        case Series::II:
            shear_rate_ = params_.rate;
            B_rate_ = 0.0;
            break;
        case Series::III:
            shear_rate_ = 0.0;
            B_rate_ = -params_.rate / k;  // Gamma = |B| k grows at the rate
            break;
        case Series::IV:
            if (stage == 0) {
                shear_rate_ = params_.rate;
                B_rate_ = 0.0;
            } else {
                inc_ = increment();
                stage_duration_ = inc_.peak_strain(k) / params_.rate;
                // A hold keeps the cell and the profile where the uniform stage left them.
                shear_rate_ = params_.hold ? 0.0 : inc_.dA / stage_duration_;
                B_rate_ = params_.hold || params_.uniform_control ? 0.0 : inc_.dB / stage_duration_;
            }
            break;
    }
}

void Loading::advance(double dt, double /*l2_now*/) {
    if (done_) return;
    stage_time_ += dt;
    A_ += shear_rate_ * dt;
    B_ += B_rate_ * dt;
    const double k = wave_number();
    switch (params_.series) {
        case Series::I:
        case Series::II:
            lambda_ = A_;
            break;
        case Series::III:
            lambda_ = std::abs(B_) * k;
            break;
        case Series::IV:
            lambda_ = stage_ == 0 ? A_ : std::min(1.0, stage_time_ / stage_duration_);
            break;
    }
    if (lambda_ >= lambda_end() * (1.0 - 1e-12)) {
        if (params_.series == Series::IV && stage_ == 0) {
            enter_stage(1);
        } else {
            done_ = true;
            shear_rate_ = 0.0;
            B_rate_ = 0.0;
        }
    }
}

void Loading::restart_increment() {
    if (params_.series != Series::IV || stage_ != 1 || stage_time_ != 0.0 || done_)
        throw std::logic_error(
            "Loading::restart_increment: not at the start of a Series IV increment");
    enter_stage(1);
}

std::vector<double> Loading::save() const {
    return {static_cast<double>(stage_),
            done_ ? 1.0 : 0.0,
            lambda_,
            A_,
            B_,
            shear_rate_,
            B_rate_,
            stage_time_,
            stage_duration_,
            inc_.dA,
            inc_.dB,
            inc_.sin_theta,
            A_at_stage_,
            B_at_stage_,
            l2_start_};
}

void Loading::restore(std::span<const double> s) {
    if (s.size() != 15) throw std::runtime_error("loading checkpoint has the wrong size");
    stage_ = static_cast<int>(s[0]);
    done_ = s[1] != 0.0;
    lambda_ = s[2];
    A_ = s[3];
    B_ = s[4];
    shear_rate_ = s[5];
    B_rate_ = s[6];
    stage_time_ = s[7];
    stage_duration_ = s[8];
    inc_ = {s[9], s[10], s[11]};
    A_at_stage_ = s[12];
    B_at_stage_ = s[13];
    l2_start_ = s[14];
}

}  // namespace demlab::protocol
