#include "reproduce/csv_tables.hpp"

#include <fstream>
#include <stdexcept>

namespace demlab::reproduce {

namespace {
std::ofstream open_csv(const std::filesystem::path& p) {
    std::ofstream out(p);
    if (!out) throw std::runtime_error("cannot write " + p.string());
    out.precision(10);
    return out;
}

void estimate_cells(std::ostream& o, const Estimate& e) {
    o << ',' << e.mean << ',' << e.standard_error << ',' << e.n;
}
}  // namespace

void write_csv_tables(const Measurements& m, const std::filesystem::path& dir) {
    std::filesystem::create_directories(dir);
    {
        auto o = open_csv(dir / "series_ii.csv");
        o << "gamma,sigma21_mean,sigma21_se,runs\n";
        const auto& c = m.series_ii.sigma21;
        for (std::size_t i = 0; i < c.gamma.size(); ++i)
            if (c.count[i] > 0)
                o << c.gamma[i] << ',' << c.mean[i] << ',' << c.standard_error[i] << ','
                  << c.count[i] << '\n';
    }
    {
        auto o = open_csv(dir / "series_iii_bins.csv");
        o << "ratio_pp_lo,ratio_pp_hi,ratio_p_lo,ratio_p_hi,samples,gamma,sigma21_mean,sigma21_se,"
             "count\n";
        for (const auto& b : m.series_iii.bins)
            for (std::size_t i = 0; i < b.gamma.size(); ++i)
                if (b.count[i] > 0)
                    o << b.ratio_pp_lo << ',' << b.ratio_pp_hi << ',' << b.ratio_p_lo << ','
                      << b.ratio_p_hi << ',' << b.samples << ',' << b.gamma[i] << ',' << b.mean[i]
                      << ',' << b.standard_error[i] << ',' << b.count[i] << '\n';
    }
    {
        auto o = open_csv(dir / "small_strain_moduli.csv");
        o << "n,ratio_pp,G,G_se,samples\n";
        for (const auto& p : m.small_strain.points) {
            o << p.n << ',' << p.ratio_pp;
            estimate_cells(o, p.G);
            o << '\n';
        }
    }
    {
        auto o = open_csv(dir / "small_strain_fit.csv");
        o << "G0,G0_se,B2,B2_se,points,lambda,lambda_se\n";
        if (m.small_strain.fit) {
            const auto& f = m.small_strain.fit->fit;
            o << f.a << ',' << f.se_a << ',' << f.b << ',' << f.se_b << ',' << f.n << ',';
            if (m.small_strain.spacing)
                o << m.small_strain.spacing->lambda << ',' << m.small_strain.spacing->se_lambda;
            else
                o << ',';
            o << '\n';
        }
    }
    const SeriesIIILocal& l = m.series_iii_local;
    {
        auto o = open_csv(dir / "rotations.csv");
        o << "n,phi,height,rotation_mean,mean_field_rotation\n";
        for (const auto& r : l.rotations)
            o << r.n << ',' << r.phi << ',' << r.height << ',' << r.rotation_mean << ','
              << r.mean_field << '\n';
    }
    {
        auto o = open_csv(dir / "strengths.csv");
        o << "n,ratio_p,sigma21_at_1,sigma21_at_4,deviation_1,deviation_4\n";
        for (const auto& s : l.strengths)
            o << s.n << ',' << s.ratio_p << ',' << s.at_1 << ',' << s.at_4 << ',' << s.deviation_1
              << ',' << s.deviation_4 << '\n';
    }
    {
        auto o = open_csv(dir / "sigma21_plane.csv");
        o << "n,gamma,gamma_p,sigma21\n";
        for (const auto& p : l.plane)
            o << p.n << ',' << p.gamma << ',' << p.gamma_p << ',' << p.sigma21 << '\n';
    }
    {
        auto o = open_csv(dir / "table2.csv");
        o << "gamma_o";
        for (const char* k : {"G_plus", "series_ii_slope", "G_minus", "B1_zero", "B1_plus04",
                              "B1_minus04", "B2_plus", "B2_minus"})
            o << ',' << k << ',' << k << "_se," << k << "_n";
        o << '\n';
        const Estimate none{NAN, 0.0, 0};
        for (const auto& r : m.series_iv.rows) {
            const Estimate* slope = stage_slope_at(m.series_ii, r.gamma_o);
            o << r.gamma_o;
            for (const auto* e : {&r.G_plus, slope ? slope : &none, &r.G_minus, &r.B1_zero,
                                  &r.B1_plus, &r.B1_minus, &r.B2_plus, &r.B2_minus})
                estimate_cells(o, *e);
            o << '\n';
        }
    }
}

}  // namespace demlab::reproduce
