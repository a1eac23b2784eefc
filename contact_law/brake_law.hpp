// Brake's elastoplastic normal contact law for frictionless spheres and flat walls: its arithmetic,
// once, for both engines. The YADE plugin (contact_law/Brake.hpp, Brake.cpp) and the LAMMPS sub-model
// (contact_law/lammps/gran_sub_mod_normal_brake.*) keep only their framework's glue (classes,
// attributes, history slots) and call these. Equations: docs/model.md section 2; contact_law/brake.py
// is the independent numpy twin the tests compare against.
//
// Plain C++17 in double precision, no engine included. The order of the operations is part of the
// contract: both engines, and the tests that compare them to the bit, rely on it.
#pragma once

#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>

namespace brake_law {

constexpr double pi = 3.14159265358979323846;
//! The constant of the yield overlap d_y = R*/0.3842 (pi sigma_y / (2 E*))^2 (brake.py YIELD_CONSTANT).
constexpr double yield_constant = 0.3842;

/******************** the material's checks *********************************/

//! refuse(attribute, rule, value) for the first elastic constant out of range.
template <class Refuse> void check_elastic(double young, double poisson, Refuse refuse)
{
	if (!(young > 0)) refuse("young", "be > 0 Pa", young);
	if (!(poisson > -1 && poisson < 0.5)) refuse("poisson", "lie in (-1, 0.5)", poisson);
}

//! refuse(attribute, rule, value) for the first plastic constant that makes the law meaningless.
template <class Refuse> void check_plastic(double sigma_y, double n, double p0, Refuse refuse)
{
	if (!(sigma_y > 0)) refuse("sigma_y", "be > 0 Pa", sigma_y);
	if (!(n >= 2)) refuse("n", "be >= 2 (Meyer exponent)", n);
	// d_p > d_y  <=>  9 p0^2 > sigma_y^2 / 0.3842, whatever R* and E*
	const double p0_min = sigma_y / (3 * std::sqrt(yield_constant));
	if (!(p0 > p0_min)) {
		std::ostringstream rule;
		rule << "exceed sigma_y/(3 sqrt(0.3842)) = " << p0_min << " Pa so that d_p > d_y"; // 6 digits, as brake.py
		refuse("p0", rule.str(), p0);
	}
}

/******************** the constants of a contact *********************************/

//! 1/E* = (1 - nu_1^2)/E_1 + (1 - nu_2^2)/E_2.
inline double effective_modulus(double young_1, double poisson_1, double young_2, double poisson_2)
{
	return 1 / ((1 - poisson_1 * poisson_1) / young_1 + (1 - poisson_2 * poisson_2) / young_2);
}

//! R* = 1/(1/R_1 + 1/R_2); a flat wall has R = infinity, so R* is the sphere's radius there.
inline double effective_radius(double R_1, double R_2) { return 1 / (1 / R_1 + 1 / R_2); }

//! Of two materials, the one whose sigma_y, n and p0 a contact takes: the lower yield stress (the first of equals).
inline bool first_is_softer(double sigma_y_1, double sigma_y_2) { return sigma_y_1 <= sigma_y_2; }

//! What every contact between two materials shares, whatever its radius.
struct Scales {
	double E_star; //!< effective modulus [Pa]
	double n, p0;  //!< Meyer exponent and plastic-flow pressure of the softer material
	double yield;  //!< (pi sigma_y / (2 E*))^2, so that d_y = R*/0.3842 yield
	double plastic; //!< (3 pi p0 / (2 E*))^2, so that d_p = plastic R*
};

inline Scales scales_of(double E_star, double sigma_y, double n, double p0)
{
	return { E_star, n, p0, std::pow(pi * sigma_y / (2 * E_star), 2), std::pow(3 * pi * p0 / (2 * E_star), 2) };
}

//! Contact radius at full plastic flow, a_p = sqrt(2 R* d_p) [m].
inline double plastic_radius(const Scales& s, double R_star) { return std::sqrt(2 * R_star * (s.plastic * R_star)); }

//! pi p0 / a_p^(n-2), so that the fully plastic force is plastic_coeff a^n (the one pow() of a contact's life).
inline double plastic_coeff(const Scales& s, double a_p) { return pi * s.p0 / std::pow(a_p, s.n - 2); }

/******************** the laws of one contact *********************************/

//! A contact's constants and its force laws.
struct Pair {
	double E_star, R_star, n;
	double kno;           //!< Hertz coefficient 4/3 E* sqrt(R*) [N/m^1.5]
	double d_y, F_y, d_p; //!< yield overlap, yield force F_H(d_y), overlap of full plastic flow
	double plastic_coeff; //!< pi p0 / a_p^(n-2)

	//! Hertz force F_H(d) = 4/3 E* sqrt(R*) d^1.5.
	double hertz(double d) const { return kno * d * std::sqrt(d); }

	//! Virgin loading force F_L(d).
	double loading(double d) const
	{
		const double F_H = hertz(d);
		if (d <= d_y) return F_H;
		const double S     = 1 / std::cosh((n - 1) * (d - d_y) / (d_p - d_y));
		const double a     = std::sqrt((2 - S) * R_star * d);
		const double blend = S * F_H + (1 - S) * plastic_coeff * std::pow(a, n);
		// the blend alone overshoots Hertz slightly just past d_y, which would make E_p < 0 there
		return std::min(F_H, blend);
	}

	//! Integral of F_L between two overlaps past d_y (composite Simpson).
	double loading_work(double from, double F_from, double to, double F_to) const
	{
		// Panels no wider than a tenth of the lower end keep Simpson's relative error below ~1e-8 even
		// for the large overlap increments of strong shocks; ordinary steps need a single panel.
		const int    panels = int(std::min(10000.0, std::max(1.0, std::ceil((to - from) / (0.1 * from)))));
		const double h      = (to - from) / panels;
		double       sum    = F_from + F_to;
		for (int i = 0; i < panels; i++) {
			sum += 4 * loading(from + (i + 0.5) * h);
			if (i > 0) sum += 2 * loading(from + i * h);
		}
		return sum * h / 6;
	}

	//! Elastic unloading and reloading force F_U at d < d_max: Hertz of radius R_bar from d_R, none below.
	double unloading(double d, double d_R, double R_bar) const
	{
		const double gap = d - d_R;
		return gap > 0 ? 4. / 3. * E_star * std::sqrt(R_bar) * gap * std::sqrt(gap) : 0;
	}
};

inline Pair pair_of(const Scales& s, double R_star, double plastic_coeff)
{
	Pair p;
	p.E_star        = s.E_star;
	p.R_star        = R_star;
	p.n             = s.n;
	p.kno           = 4. / 3. * s.E_star * std::sqrt(R_star);
	p.d_y           = R_star / yield_constant * s.yield;
	p.F_y           = p.hertz(p.d_y);
	p.d_p           = s.plastic * R_star;
	p.plastic_coeff = plastic_coeff;
	return p;
}

/******************** the history of one contact *********************************/

//! A contact's loading history; all zero for a virgin contact.
struct History {
	double d_max = 0; //!< largest overlap reached on the virgin curve [m]
	double F_max = 0; //!< F_L(d_max) [N]
	double d_R   = 0; //!< residual overlap below which the unloaded contact carries no force [m]
	double R_bar = 0; //!< deformed radius of the unloading branch [m]
	double W_L   = 0; //!< work of the virgin loading force up to d_max [J]
	double E_p   = 0; //!< plastic energy dissipated, W_L - 2/5 F_max (d_max - d_R) [J]
};

//! Move the virgin-curve history to d >= h.d_max; returns F_L(d).
inline double load_to(const Pair& p, double d, History& h)
{
	const double F_L = p.loading(d);
	if (d <= p.d_y) {
		h.W_L   = 0.4 * F_L * d; // Hertz, closed form
		h.d_R   = 0;
		h.R_bar = p.R_star;
	} else {
		if (h.d_max < p.d_y) h.W_L = 0.4 * p.F_y * p.d_y + p.loading_work(p.d_y, p.F_y, d, F_L);
		else h.W_L += p.loading_work(h.d_max, h.F_max, d, F_L);
		h.d_R   = d * (1 - F_L / p.hertz(d));
		h.R_bar = 9 * F_L * F_L / (16 * p.E_star * p.E_star * std::pow(d - h.d_R, 3));
	}
	h.d_max = d;
	h.F_max = F_L;
	return F_L;
}

//! The history of a contact loaded before to d_max with E_p dissipated (a state handed over):
//! F_max, d_R and R_bar follow from d_max, W_L from E_p = W_L - 2/5 F_max (d_max - d_R).
inline History loaded_before(const Pair& p, double d_max, double E_p)
{
	History h;
	load_to(p, d_max, h);
	h.E_p = E_p;
	h.W_L = E_p + 0.4 * h.F_max * (h.d_max - h.d_R);
	return h;
}

//! The contact has been loaded past its yield overlap.
inline bool yielded(const Pair& p, const History& h) { return h.d_max > p.d_y; }

//! Elastic energy stored at overlap d under force F, 2/5 F (d - d_R) [J].
inline double elastic_energy(double F, double d, double d_R) { return 0.4 * F * std::max(d - d_R, 0.0); }

//! One step of the law at overlap d > 0.
struct Response {
	double F;       //!< the repulsive normal force [N]
	double dE_p;    //!< plastic energy dissipated by this step [J] (>= 0)
	bool   virgin;  //!< the step loaded the virgin curve (d >= d_max)
};

//! Virgin loading past d_max, elastic unloading and reloading below it; advances the history.
inline Response respond(const Pair& p, double d, History& h)
{
	if (d >= h.d_max) {
		const double F = load_to(p, d, h);
		// E_p is monotone in d_max; max() only stops round-off (1e-16 F_y d_y) from running it backwards
		const double E_p  = std::max(h.E_p, h.W_L - 0.4 * h.F_max * (h.d_max - h.d_R));
		const double dE_p = E_p - h.E_p;
		h.E_p             = E_p;
		return { F, dE_p, true };
	}
	return { p.unloading(d, h.d_R, h.R_bar), 0.0, false };
}

//! One step of a contact in an engine: the force, the stiffness that bounds the stable time step,
//! the plastic energy dissipated and whether the contact has yielded.
struct ContactStep {
	double F, kn, dE_p;
	bool   yielded;
};

//! A contact at overlap d > 0 under Brake's law, or under Hertz's (elastic: the history is neither
//! used nor advanced, and yielded means d > d_y now). kn is Hertz's stiffness 2 E* sqrt(R* d) at
//! max(d, d_max): unloading a yielded contact is stiffer than its plastic loading. yielded_before:
//! the contact's flag so far, which Brake's law only ever sets, on the virgin curve.
inline ContactStep contact_step(const Pair& p, double d, History& h, bool elastic, bool yielded_before)
{
	if (elastic) return { p.hertz(d), 1.5 * p.kno * std::sqrt(d), 0.0, d > p.d_y };
	const Response r = respond(p, d, h);
	return { r.F, 1.5 * p.kno * std::sqrt(std::max(d, h.d_max)), r.dE_p, yielded_before || (r.virgin && yielded(p, h)) };
}

} // namespace brake_law
