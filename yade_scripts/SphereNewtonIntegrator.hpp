// NewtonIntegrator's leapfrog step for scenes of spheres and walls, in a leaner loop: a body whose
// rotations are all blocked skips the angular work, and zero damping skips Cundall's damping.
#pragma once

#include <pkg/dem/NewtonIntegrator.hpp>

namespace yade { // Cannot have #include directive inside.

class SphereNewtonIntegrator : public NewtonIntegrator {
	// can this step take the lean loop (otherwise NewtonIntegrator::action does it)?
	bool leanStepApplies();
	// the step of one body: what NewtonIntegrator::action does for a non-clump body on the spherical rotation path
	void moveBody(const shared_ptr<Body>& body, const Real& dt);
	size_t checkedBodies = 0; // body count at the last check for clumps and aspherical bodies
	bool   bodiesFit     = false;

public:
	void action() override;
	// clang-format off
	YADE_CLASS_BASE_DOC_ATTRS(SphereNewtonIntegrator,NewtonIntegrator,"A :yref:`NewtonIntegrator` that gives the same numbers, to the bit, in a leaner loop for bodies that are neither clumps nor :yref:`aspherical<Body.aspherical>` (spheres, boxes, walls): the velocity, position and spherical-rotation leapfrog of NewtonIntegrator with :yref:`blockedDOFs<State.blockedDOFs>`, gravity and Cundall's damping, but a body whose rotations are all blocked skips the angular acceleration and its damping (both zero), and :yref:`damping<NewtonIntegrator.damping>` = 0 skips Cundall's damping (a factor of exactly 1). The quaternion is still normalised every step and the largest displacement still kept for the collider. A step with energy tracking, a periodic cell, density scaling, a clump or an aspherical body is done by NewtonIntegrator itself. The loop fetches the memory of the bodies ahead of it (:yref:`prefetchDistance<SphereNewtonIntegrator.prefetchDistance>`), which changes no number. The other attributes are NewtonIntegrator's.",
		((int,prefetchDistance,8,Attr::noSave,"How many bodies ahead the loop fetches a body's state and bound (twice as far, the body); 0: none. Not saved: a saved scene reads as before it existed."))
	);
	// clang-format on
	DECLARE_LOGGER;
};
REGISTER_SERIALIZABLE(SphereNewtonIntegrator);

} // namespace yade
