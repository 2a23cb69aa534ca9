#pragma once
// The periodic cell: a 2D lattice with basis (l1, 0) and (delta, l2), where delta = A*l2 - k*l1 is
// the Lees-Edwards image offset reduced into [-l1/2, l1/2]. Particles live in reduced coordinates
// s in [0,1)^2 (x = h s), so any change of the cell (servo on l2, shear A) moves every particle
// affinely without a separate remapping step, and the sheared seam needs no special case.

#include <array>
#include <cmath>

namespace demlab::dem {

struct Vec2 {
    double x = 0.0;
    double y = 0.0;
};

/// Velocity gradient of the cell's affine field (L21 is always zero for this cell shape).
struct VelocityGradient {
    double l11 = 0.0;  ///< d(v1)/d(x1) = rate of l1
    double l12 = 0.0;  ///< d(v1)/d(x2) = shear rate seen by the material
    double l22 = 0.0;  ///< d(v2)/d(x2) = rate of l2
};

class Cell {
  public:
    Cell() = default;
    /// l1, l2 > 0 in D50; shear = A (the cell's total engineering shear strain).
    Cell(double l1, double l2, double shear = 0.0) : l1_(l1), l2_(l2), shear_(shear) { reduce(); }

    double l1() const { return l1_; }
    double l2() const { return l2_; }
    double area() const { return l1_ * l2_; }
    /// Total shear strain A: the image above is offset by A*l2 (mod l1).
    double shear() const { return shear_; }
    /// Image offset of the lattice basis actually used, in [-l1/2, l1/2] after reduce().
    double offset() const { return shear_ * l2_ - static_cast<double>(wraps_) * l1_; }
    /// How many times l1 has been subtracted from A*l2 to keep the offset reduced.
    long wraps() const { return wraps_; }

    /// Real-space vector of a reduced-coordinate difference.
    Vec2 to_real(double ds1, double ds2) const { return {l1_ * ds1 + offset() * ds2, l2_ * ds2}; }
    /// Reduced-coordinate difference of a real-space vector.
    Vec2 to_reduced(double dx, double dy) const {
        const double ds2 = dy / l2_;
        return {(dx - offset() * ds2) / l1_, ds2};
    }

    /// Advances the cell by one step of the given rates (strain rates of l1, l2 and dA/dt).
    void advance(double rate11, double rate22, double shear_rate, double dt) {
        l1_ *= 1.0 + rate11 * dt;
        l2_ *= 1.0 + rate22 * dt;
        shear_ += shear_rate * dt;
    }
    /// Affine field L = dh/dt h^-1 implied by the rates: with h = [[l1, A l2 - k l1], [0, l2]],
    /// L11 = rate11, L22 = rate22 and L12 = dA/dt + A (rate22 - rate11).
    VelocityGradient velocity_gradient(double rate11, double rate22, double shear_rate) const {
        return {rate11, shear_rate + shear_ * (rate22 - rate11), rate22};
    }

    /// True when the offset has left [-l1/2, l1/2]: the lattice basis must be reduced (which
    /// changes reduced coordinates, so the neighbour list must be rebuilt at the same time).
    bool needs_reduction() const { return std::abs(offset()) > 0.5 * l1_; }
    /// Reduces the offset; returns the number of l1's subtracted (s1 += k*s2 keeps x = h s).
    long reduce() {
        const long k = static_cast<long>(std::floor(offset() / l1_ + 0.5));
        wraps_ += k;
        return k;
    }

    /// Perpendicular widths of the cell (distance between opposite sides).
    double width1() const { return l1_ * l2_ / std::hypot(offset(), l2_); }
    double width2() const { return l2_; }

    bool operator==(const Cell&) const = default;

  private:
    double l1_ = 1.0;
    double l2_ = 1.0;
    double shear_ = 0.0;
    long wraps_ = 0;
};

}  // namespace demlab::dem
