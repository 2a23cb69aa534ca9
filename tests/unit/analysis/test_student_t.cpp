#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "analysis/student_t.hpp"

namespace demlab::analysis {
namespace {

TEST(StudentT, IncompleteBetaMatchesClosedForms) {
    // I_x(1, 1) = x; I_x(a, 1) = x^a; I_x(1, b) = 1 - (1 - x)^b.
    for (double x : {0.0, 0.1, 0.37, 0.5, 0.9, 1.0}) {
        EXPECT_NEAR(regularized_incomplete_beta(1.0, 1.0, x), x, 1e-14);
        EXPECT_NEAR(regularized_incomplete_beta(3.5, 1.0, x), std::pow(x, 3.5), 1e-14);
        EXPECT_NEAR(regularized_incomplete_beta(1.0, 2.5, x), 1.0 - std::pow(1.0 - x, 2.5), 1e-14);
    }
    // Symmetry I_x(a, b) = 1 - I_{1-x}(b, a).
    EXPECT_NEAR(regularized_incomplete_beta(4.0, 0.5, 0.3),
                1.0 - regularized_incomplete_beta(0.5, 4.0, 0.7), 1e-14);
    EXPECT_THROW(regularized_incomplete_beta(0.0, 1.0, 0.5), std::invalid_argument);
    EXPECT_THROW(regularized_incomplete_beta(1.0, 1.0, 1.5), std::invalid_argument);
}

TEST(StudentT, QuantileMatchesClosedFormsForOneAndTwoDegrees) {
    for (double p : {0.6, 0.9, 0.975, 0.995, 0.3, 0.025}) {
        // nu = 1 (Cauchy): tan(pi (p - 1/2)); nu = 2: (2p - 1) / sqrt(2 p (1 - p)).
        const double t1 = std::tan(std::numbers::pi * (p - 0.5));
        const double t2 = (2.0 * p - 1.0) / std::sqrt(2.0 * p * (1.0 - p));
        EXPECT_NEAR(student_t_quantile(p, 1.0), t1, 1e-9 * std::max(1.0, std::fabs(t1)));
        EXPECT_NEAR(student_t_quantile(p, 2.0), t2, 1e-9 * std::max(1.0, std::fabs(t2)));
    }
}

TEST(StudentT, QuantileMatchesTablesAndNormalLimit) {
    EXPECT_NEAR(student_t_quantile(0.975, 7.0), 2.364624252, 1e-8);
    EXPECT_NEAR(student_t_quantile(0.975, 10.0), 2.228138852, 1e-8);
    EXPECT_NEAR(student_t_quantile(0.975, 30.0), 2.042272456, 1e-8);
    EXPECT_NEAR(student_t_quantile(0.995, 5.0), 4.032142984, 1e-8);
    EXPECT_NEAR(student_t_quantile(0.975, 1e7), 1.959963985, 1e-6);
    EXPECT_DOUBLE_EQ(student_t_quantile(0.5, 4.0), 0.0);
    // Round trip through the CDF.
    for (double nu : {1.0, 3.0, 12.5, 200.0}) {
        for (double p : {0.01, 0.2, 0.75, 0.999}) {
            EXPECT_NEAR(student_t_cdf(student_t_quantile(p, nu), nu), p, 1e-12);
        }
    }
    EXPECT_THROW(student_t_quantile(1.0, 3.0), std::invalid_argument);
    EXPECT_THROW(student_t_quantile(0.9, 0.0), std::invalid_argument);
}

}  // namespace
}  // namespace demlab::analysis
