// A small engine for the impact run: the work of kinematic walls summed every step, and the state
// of the granules in one call, so that recording needs no Python loop over bodies.
#pragma once

#include <core/Body.hpp>
#include <core/GlobalEngine.hpp>

namespace yade { // Cannot have #include directive inside.

class ImpactProbe : public GlobalEngine {
public:
	void                action() override;
	boost::python::dict granuleArrays(Body::id_t first) const;
	// clang-format off
	YADE_CLASS_BASE_DOC_ATTRS_CTOR_PY(ImpactProbe,GlobalEngine,"Sums, every step, the work done on the granules by the kinematic bodies :yref:`ids<ImpactProbe.ids>` (walls moved at a set velocity): $W \\mathrel{+}= -\\vec F_w\\cdot\\vec v_w\\,\\Delta t$, with $\\vec F_w$ the force of this step on the wall. Place it after the :yref:`InteractionLoop` and before the :yref:`NewtonIntegrator`.",
		((vector<Body::id_t>,ids,,,"Kinematic bodies whose work is summed."))
		((Real,work,0,,"Work done on the granules by those bodies since the last reset [J]."))
		,
		/*ctor*/,
		.def("granuleArrays",&ImpactProbe::granuleArrays,(boost::python::arg("first")=0),"Positions, velocities, masses and radii of the spheres with id >= first, as a dict of lists x, y, vx, vy, mass, radius.")
	);
	// clang-format on
};
REGISTER_SERIALIZABLE(ImpactProbe);

} // namespace yade
