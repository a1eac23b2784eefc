// A prescribed overlap history through contact_law/brake_law.hpp alone, no engine: one contact between
// two materials, the plastic energy summed over the contacts it makes (a contact ends when d <= 0).
//   brake_law_history < INPUT
// INPUT: E nu sigma_y n p0 of each material, R_1 R_2 ("inf": a flat wall), then overlaps [m].
// Prints a line per overlap: F [N], E_p of all contacts so far [J], U [J] (%.17g). A material out of
// range prints "refused: <attribute> must <rule>, got <value>" and exits 1. tests/test_law_header.py.

#include "brake_law.hpp"

#include <cstdio>
#include <cstdlib>
#include <string>

int main()
{
	double material[2][5], R_1, R_2;
	for (auto& m : material)
		for (double& value : m)
			if (std::scanf("%lf", &value) != 1) return 2;
	if (std::scanf("%lf %lf", &R_1, &R_2) != 2) return 2;
	auto refuse = [](const char* attribute, const std::string& rule, double value) {
		std::printf("refused: %s must %s, got %.17g\n", attribute, rule.c_str(), value);
		std::exit(1);
	};
	for (const auto& m : material) {
		brake_law::check_elastic(m[0], m[1], refuse);
		brake_law::check_plastic(m[2], m[3], m[4], refuse);
	}
	const double* soft   = brake_law::first_is_softer(material[0][2], material[1][2]) ? material[0] : material[1];
	const double  E_star = brake_law::effective_modulus(material[0][0], material[0][1], material[1][0], material[1][1]);
	const auto    scales = brake_law::scales_of(E_star, soft[2], soft[3], soft[4]);
	const double  R_star = brake_law::effective_radius(R_1, R_2);
	const auto    pair   = brake_law::pair_of(scales, R_star, brake_law::plastic_coeff(scales, brake_law::plastic_radius(scales, R_star)));

	brake_law::History history;
	double             E_p = 0, d;
	while (std::scanf("%lf", &d) == 1) {
		double F = 0, U = 0;
		if (d > 0) {
			const brake_law::Response step = brake_law::respond(pair, d, history);
			F                              = step.F;
			E_p += step.dE_p;
			U = brake_law::elastic_energy(F, d, history.d_R);
		} else {
			history = brake_law::History(); // separation ends the contact and its history
		}
		std::printf("%.17g %.17g %.17g\n", F, E_p, U);
	}
	return 0;
}
