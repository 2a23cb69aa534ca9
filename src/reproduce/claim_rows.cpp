#include "reproduce/claim_rows.hpp"

namespace demlab::reproduce::detail {

Claim make_claim(std::string quantity, std::string where, std::string paper, double lo, double hi) {
    Claim c;
    c.quantity = std::move(quantity), c.where = std::move(where), c.paper_text = std::move(paper);
    c.paper_lo = lo, c.paper_hi = hi;
    return c;
}

Claim from_estimate(std::string quantity, std::string where, std::string paper, double lo,
                    double hi, const Estimate& e, std::string samples_text) {
    Claim c = make_claim(std::move(quantity), std::move(where), std::move(paper), lo, hi);
    c.measured = e.n > 0;
    c.value = e.mean;
    c.standard_error = e.standard_error;
    c.samples = e.n;
    c.samples_text = std::move(samples_text);
    return c;
}

}  // namespace demlab::reproduce::detail
