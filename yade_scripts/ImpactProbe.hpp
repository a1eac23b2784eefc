// A small engine for the impact run: the work of kinematic walls summed every step, a watch on the
// stable time step, and the state of the granules in one call, so that recording needs no Python
// loop over bodies.
#pragma once

#include <core/Body.hpp>
#include <core/GlobalEngine.hpp>
#include <limits>
#include <unordered_set>

namespace yade { // Cannot have #include directive inside.

class ImpactProbe : public GlobalEngine {
public:
	void                action() override;
	void                checkStability();
	boost::python::object granuleData(Body::id_t first) const;
	void                resetStability();
	void                markContacts();
	boost::python::dict contactCounts(Real overlapFraction) const;
	// clang-format off
	YADE_CLASS_BASE_DOC_ATTRS_CTOR_PY(ImpactProbe,GlobalEngine,"Sums, every step, the work done on the granules by the kinematic bodies :yref:`ids<ImpactProbe.ids>` (walls moved at a set velocity), by the trapezoidal rule over the last step's move: $W \\mathrel{+}= \\tfrac12(\\vec F_{n-1}+\\vec F_n)\\cdot\\vec v_{n-1}\\,\\Delta t_{n-1}$, with $\\vec F_n$ the force of this step on the granules by the wall. So $W$ is the work up to the positions at which this step's contacts were computed, the same moment as their elastic and plastic energies. Every :yref:`stabilityPeriod<ImpactProbe.stabilityPeriod>` steps it also finds the critical step of the contacts: $\\Delta t_c=\\min_i 2\\sqrt{m_i/K_i}$ over dynamic bodies $i$, with $K_i=\\max(\\sum_c k_n n_x^2, \\sum_c k_n n_y^2, \\sum_c k_n n_z^2)$ the largest diagonal term of the body's stiffness over its contacts $c$. A diagonal term bounds the largest eigenvalue of the stiffness matrix from below, so a step above $\\Delta t_c$ is certainly unstable for the leapfrog integrator. Place it after the :yref:`InteractionLoop` (and any time stepper) and before the :yref:`NewtonIntegrator`.",
		((vector<Body::id_t>,ids,,,"Kinematic bodies whose work is summed."))
		((Real,work,0,,"Work done on the granules by those bodies since the last reset [J]."))
		((int,stabilityPeriod,1,,"Check the critical step every this many steps (0: never)."))
		((Real,criticalDt,std::numeric_limits<Real>::infinity(),Attr::readonly,"Critical step $\\Delta t_c$ of the contacts at the last check [s]."))
		((Real,minCriticalDt,std::numeric_limits<Real>::infinity(),Attr::readonly,"Smallest :yref:`criticalDt<ImpactProbe.criticalDt>` since the last :yref:`resetStability<ImpactProbe.resetStability>` [s]."))
		((Real,knMax,0,Attr::readonly,"Stiffest single contact ($k_n$ of :yref:`NormShearPhys`) seen since the last reset [N/m]."))
		((Real,maxDtRatio,0,Attr::readonly,"Largest $\\Delta t/\\Delta t_c$ seen since the last reset; above 1 the integration is unstable."))
		,
		/*ctor*/,
		.def("granuleData",&ImpactProbe::granuleData,(boost::python::arg("first")=0),"The spheres with id >= first as one ``bytes`` object of 8 rows of $n$ doubles: x, y, vx, vy, fx, fy (the force of the last step's contacts), mass, radius. ``numpy.frombuffer(probe.granuleData()).reshape(8, -1)`` reads it without a copy.")
		.def("resetStability",&ImpactProbe::resetStability,"Forget the stability record (minCriticalDt, knMax, maxDtRatio).")
		.def("checkStability",&ImpactProbe::checkStability,"Find the critical step of the contacts now (what the engine does every stabilityPeriod steps).")
		.def("markContacts",&ImpactProbe::markContacts,"Remember the pairs in contact now (the moment of impact), for :yref:`contactCounts<ImpactProbe.contactCounts>`.")
		.def("contactCounts",&ImpactProbe::contactCounts,(boost::python::arg("overlapFraction")),"Real contacts now, as a dict: ``n_contacts``; ``n_new``, those whose pair was not in contact at :yref:`markContacts<ImpactProbe.markContacts>`; ``max_overlap_ratio``, the largest overlap over overlapFraction times the contact's diameter ($R_1+R_2$ between spheres, $2R$ against a wall).")
	);
	// clang-format on

private:
	std::vector<Vector3r>           stiffness; // per body, diagonal of the contact stiffness matrix
	std::unordered_set<uint64_t>    marked;    // pairs in contact at markContacts, as id1 * 2^32 + id2
	std::vector<Real>               radii;     // per id at markContacts: a sphere's radius, infinite for a wall
	struct Previous {
		Vector3r force = Vector3r::Zero(), vel = Vector3r::Zero();
		Real     dt    = 0;
	};
	std::vector<Previous> previous; // per id: the last step's force, velocity and dt
};
REGISTER_SERIALIZABLE(ImpactProbe);

} // namespace yade
