#pragma once
/// What the validation tests against gas theory share: the periodic box of unit discs they run
/// in (sim/ElasticGas.hpp), and Henderson's contact value of the pair correlation.

#include "sim/ElasticGas.hpp"

namespace grainreel::sim::testing {

using sim::periodicElasticGas;

/// g(sigma) of hard discs at area fraction eta, from Henderson's equation of state
/// (D. Henderson, Mol. Phys. 30, 971 (1975)).
inline double hendersonContact(double eta) { return (1.0 - 7.0 * eta / 16.0) / ((1.0 - eta) * (1.0 - eta)); }

}  // namespace grainreel::sim::testing
